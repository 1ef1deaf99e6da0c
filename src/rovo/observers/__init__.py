"""Velocity estimators under one contract (:mod:`rovo.observers.base`), each in a functional (batched) and a streaming form.

:data:`REGISTRY` names the estimators that run on a log of positions and
torques; one line per estimator below registers it.
"""

from rovo.observers.adaptive import AdaptiveEstimate, AdaptiveObserver, AdaptiveReducedOrder, ParameterAdaptation, SlotineLiAdaptation
from rovo.observers.backward_difference import BackwardDifference, BackwardDifferenceEstimator
from rovo.observers.base import EXPLICIT_LIMIT, Estimate, Estimator, ModelBasedEstimator, Option, Parameter
from rovo.observers.disturbance import DisturbanceEstimate, DisturbanceObserver, DisturbanceReducedOrder
from rovo.observers.ekf import (
    EkfDisturbanceEstimate,
    EkfEstimate,
    ExtendedKalman,
    ExtendedKalmanDisturbance,
    ExtendedKalmanDisturbanceFilter,
    ExtendedKalmanFilter,
)
from rovo.observers.filtered_difference import FilteredDifference, FilteredDifferenceEstimator
from rovo.observers.high_gain import HighGain
from rovo.observers.kalman_kinematic import KalmanCA, KalmanCV
from rovo.observers.levant import Levant
from rovo.observers.linear_servo import (
    LinearFullOrder,
    LinearFullOrderObserver,
    LinearFullOrderState,
    LinearReducedOrder,
    LinearReducedOrderObserver,
    LinearReducedOrderState,
    full_order_gains,
    full_order_poles,
    reduced_order_gain,
    reduced_order_pole,
)
from rovo.observers.reduced_order import ReducedOrder, ReducedOrderObserver, ReducedOrderState
from rovo.observers.registry import REGISTRY, EstimatorSpec, get, register
from rovo.observers.savitzky_golay import SavitzkyGolay
from rovo.observers.streaming import StreamingEstimator

register("observer", ReducedOrder, "reduced-order observer (3.2)-(3.4), model-based", streaming=ReducedOrderObserver)
register("adaptive", AdaptiveReducedOrder, "adaptive reduced-order observer (4.9)-(4.10): learns the model's unknown parameters",
         streaming=AdaptiveObserver)
register("filtered-difference", FilteredDifference, "first-order position filter and backward difference (3.11)")
register("difference", BackwardDifference, "plain backward difference")
register("kalman-cv", KalmanCV, "constant-velocity Kalman filter per joint (white acceleration), model-free")
register("kalman-ca", KalmanCA, "constant-acceleration Kalman filter per joint (white jerk), model-free")
register("levant", Levant, "Levant's arbitrary-order robust exact differentiator (homogeneous discretisation), model-free")
register("savitzky-golay", SavitzkyGolay, "causal Savitzky-Golay: slope of a least-squares polynomial on the last samples, model-free")
register("high-gain", HighGain, "linear high-gain observer, binomial poles at -1/eps, exactly sampled, model-free")

register("observer-dob", DisturbanceReducedOrder, "reduced-order observer with a disturbance state: integral action against model error",
         streaming=DisturbanceObserver)
register("ekf", ExtendedKalman, "extended Kalman filter of position and velocity on the model (torque process noise)",
         streaming=ExtendedKalmanFilter)
register("ekf-disturbance", ExtendedKalmanDisturbance, "extended Kalman filter with a random-walk torque disturbance state",
         streaming=ExtendedKalmanDisturbanceFilter)

__all__ = [
    "EXPLICIT_LIMIT",
    "REGISTRY",
    "AdaptiveEstimate",
    "AdaptiveObserver",
    "AdaptiveReducedOrder",
    "BackwardDifference",
    "BackwardDifferenceEstimator",
    "DisturbanceEstimate",
    "DisturbanceObserver",
    "DisturbanceReducedOrder",
    "EkfDisturbanceEstimate",
    "EkfEstimate",
    "Estimate",
    "Estimator",
    "EstimatorSpec",
    "ExtendedKalman",
    "ExtendedKalmanDisturbance",
    "ExtendedKalmanDisturbanceFilter",
    "ExtendedKalmanFilter",
    "FilteredDifference",
    "FilteredDifferenceEstimator",
    "LinearFullOrder",
    "LinearFullOrderObserver",
    "LinearFullOrderState",
    "LinearReducedOrder",
    "LinearReducedOrderObserver",
    "LinearReducedOrderState",
    "ModelBasedEstimator",
    "Option",
    "Parameter",
    "ParameterAdaptation",
    "ReducedOrder",
    "ReducedOrderObserver",
    "ReducedOrderState",
    "SlotineLiAdaptation",
    "StreamingEstimator",
    "full_order_gains",
    "full_order_poles",
    "get",
    "reduced_order_gain",
    "reduced_order_pole",
    "register",
]
