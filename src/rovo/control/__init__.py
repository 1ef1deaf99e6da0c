"""Control laws as pure functions of (measured position, velocity estimate, reference)."""

from .adaptive import AdaptiveTracking
from .pd import PDGravity
from .reference import Reference
from .tracking import ComputedTorque, ModelBasedTracking

__all__ = ["AdaptiveTracking", "ComputedTorque", "ModelBasedTracking", "PDGravity", "Reference"]
