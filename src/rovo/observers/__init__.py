"""Velocity estimators, each in a functional (batched) and a streaming form."""

from .adaptive import AdaptiveEstimate, AdaptiveObserver, AdaptiveReducedOrder, ParameterAdaptation, SlotineLiAdaptation

from .backward_difference import BackwardDifference, BackwardDifferenceEstimator
from .filtered_difference import FilteredDifference, FilteredDifferenceEstimator
from .linear_servo import (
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
from .reduced_order import ReducedOrder, ReducedOrderObserver, ReducedOrderState
from .streaming import StreamingEstimator

__all__ = [
    "AdaptiveEstimate",
    "AdaptiveObserver",
    "AdaptiveReducedOrder",
    "ParameterAdaptation",
    "SlotineLiAdaptation",
    "BackwardDifference",
    "BackwardDifferenceEstimator",
    "FilteredDifference",
    "FilteredDifferenceEstimator",
    "LinearFullOrder",
    "LinearFullOrderObserver",
    "LinearFullOrderState",
    "LinearReducedOrder",
    "LinearReducedOrderObserver",
    "LinearReducedOrderState",
    "ReducedOrder",
    "ReducedOrderObserver",
    "ReducedOrderState",
    "StreamingEstimator",
    "full_order_gains",
    "full_order_poles",
    "reduced_order_gain",
    "reduced_order_pole",
]
