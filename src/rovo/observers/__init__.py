"""Velocity estimators, each in a functional (batched) and a streaming form."""

from .backward_difference import BackwardDifference, BackwardDifferenceEstimator
from .filtered_difference import FilteredDifference, FilteredDifferenceEstimator
from .reduced_order import ReducedOrder, ReducedOrderObserver, ReducedOrderState
from .streaming import StreamingEstimator

__all__ = [
    "BackwardDifference",
    "BackwardDifferenceEstimator",
    "FilteredDifference",
    "FilteredDifferenceEstimator",
    "ReducedOrder",
    "ReducedOrderObserver",
    "ReducedOrderState",
    "StreamingEstimator",
]
