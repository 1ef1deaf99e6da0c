"""Control laws as pure functions of (measured position, velocity estimate, reference)."""

from .adaptive import AdaptiveTracking
from .force import ContactForceControl, HoganImpedance
from .pd import PDGravity
from ..reference import Reference
from .tracking import ComputedTorque, ModelBasedTracking

__all__ = ["AdaptiveTracking", "ComputedTorque", "ContactForceControl", "HoganImpedance", "ModelBasedTracking", "PDGravity", "Reference"]
