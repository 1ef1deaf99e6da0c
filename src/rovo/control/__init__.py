"""Control laws as pure functions of (measured position, velocity estimate, reference)."""

from rovo.control.adaptive import AdaptiveTracking
from rovo.control.base import Controller
from rovo.control.force import ContactForceControl, HoganImpedance
from rovo.control.pd import PDGravity
from rovo.observers.reference import Reference
from rovo.control.tracking import ComputedTorque, ModelBasedTracking

__all__ = ["AdaptiveTracking", "Controller", "ComputedTorque", "ContactForceControl", "HoganImpedance", "ModelBasedTracking", "PDGravity", "Reference"]
