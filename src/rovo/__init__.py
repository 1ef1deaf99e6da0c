"""rovo: reduced-order velocity observers for robot arms.

Estimate joint velocities from joint positions and torques with the
model-based observers of M. Erlic's thesis *Manipulator Control Using Reduced
Order Velocity Observers*, and use them for control.

>>> import rovo
>>> model = rovo.models.load("puma560-2dof")
>>> obs = rovo.ReducedOrderObserver(model, K=[20, 20], dt=0.004)
"""

from . import control, metrics, models, observers, trajectories
from .noise import PositionSensor
from .observers import (
    AdaptiveObserver,
    BackwardDifferenceEstimator,
    FilteredDifferenceEstimator,
    ReducedOrderObserver,
)
from .sim import RK4Plant, Trace, simulate
from .tuning.truth_free import select_estimator

__version__ = "0.1.0"

__all__ = [
    "AdaptiveObserver",
    "BackwardDifferenceEstimator",
    "FilteredDifferenceEstimator",
    "PositionSensor",
    "RK4Plant",
    "ReducedOrderObserver",
    "Trace",
    "control",
    "metrics",
    "models",
    "observers",
    "select_estimator",
    "simulate",
    "trajectories",
]
