"""Control laws as pure functions of (measured position, velocity estimate, reference)."""

from .pd import PDGravity
from .reference import Reference
from .tracking import ComputedTorque, ModelBasedTracking

__all__ = ["ComputedTorque", "ModelBasedTracking", "PDGravity", "Reference"]
