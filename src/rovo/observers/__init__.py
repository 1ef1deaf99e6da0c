"""Velocity estimators under one contract (:mod:`rovo.observers.base`): one class per algorithm, batched, whose ``stream(dt)`` runs it sample by sample.

:data:`REGISTRY` names the estimators that run on a log of positions and
torques; one line per estimator below registers it.
"""

from rovo.observers.adaptive import AdaptiveEstimate, AdaptiveObserver, ParameterAdaptation, SlotineLiAdaptation
from rovo.observers.backward_difference import BackwardDifference
from rovo.observers.base import (
    EXPLICIT_LIMIT,
    Estimate,
    Estimator,
    ModelBasedEstimator,
    ModelFreeEstimator,
    Option,
    Parameter,
    estimator,
)
from rovo.observers.disturbance import DisturbanceEstimate, DisturbanceObserver
from rovo.observers.ekf import EkfDisturbanceEstimate, EkfEstimate, ExtendedKalmanDisturbanceFilter, ExtendedKalmanFilter
from rovo.observers.filtered_difference import FilteredDifference
from rovo.observers.high_gain import HighGain
from rovo.observers.kalman_kinematic import KalmanCA, KalmanCV
from rovo.observers.levant import Levant
from rovo.observers.linear_servo import (
    LinearFullOrderObserver,
    LinearFullOrderState,
    LinearReducedOrderObserver,
    LinearReducedOrderState,
    full_order_gains,
    full_order_poles,
    reduced_order_gain,
    reduced_order_pole,
)
from rovo.observers.reduced_order import ReducedOrderObserver, ReducedOrderState
from rovo.observers.registry import REGISTRY, EstimatorSpec, get, register
from rovo.observers.savitzky_golay import SavitzkyGolay
from rovo.observers.streaming import StreamingEstimator

register("observer", ReducedOrderObserver, "reduced-order observer (3.2)-(3.4), model-based")
register("adaptive", AdaptiveObserver, "adaptive reduced-order observer (4.9)-(4.10): learns the model's unknown parameters")
register("filtered-difference", FilteredDifference, "first-order position filter and backward difference (3.11)")
register("difference", BackwardDifference, "plain backward difference")
register("kalman-cv", KalmanCV, "constant-velocity Kalman filter per joint (white acceleration), model-free")
register("kalman-ca", KalmanCA, "constant-acceleration Kalman filter per joint (white jerk), model-free")
register("levant", Levant, "Levant's arbitrary-order robust exact differentiator (homogeneous discretisation), model-free")
register("savitzky-golay", SavitzkyGolay, "causal Savitzky-Golay: slope of a least-squares polynomial on the last samples, model-free")
register("high-gain", HighGain, "linear high-gain observer, binomial poles at -1/eps, exactly sampled, model-free")

register("observer-dob", DisturbanceObserver, "reduced-order observer with a disturbance state: integral action against model error")
register("ekf", ExtendedKalmanFilter, "extended Kalman filter of position and velocity on the model (torque process noise)")
register("ekf-disturbance", ExtendedKalmanDisturbanceFilter, "extended Kalman filter with a random-walk torque disturbance state")

__all__ = [
    "EXPLICIT_LIMIT",
    "REGISTRY",
    "AdaptiveEstimate",
    "AdaptiveObserver",
    "BackwardDifference",
    "DisturbanceEstimate",
    "DisturbanceObserver",
    "EkfDisturbanceEstimate",
    "EkfEstimate",
    "Estimate",
    "Estimator",
    "EstimatorSpec",
    "ExtendedKalmanDisturbanceFilter",
    "ExtendedKalmanFilter",
    "FilteredDifference",
    "LinearFullOrderObserver",
    "LinearFullOrderState",
    "LinearReducedOrderObserver",
    "LinearReducedOrderState",
    "ModelBasedEstimator",
    "ModelFreeEstimator",
    "Option",
    "Parameter",
    "ParameterAdaptation",
    "ReducedOrderObserver",
    "ReducedOrderState",
    "SlotineLiAdaptation",
    "StreamingEstimator",
    "full_order_gains",
    "full_order_poles",
    "estimator",
    "get",
    "reduced_order_gain",
    "reduced_order_pole",
    "register",
]
