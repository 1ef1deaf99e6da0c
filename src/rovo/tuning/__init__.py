"""Chatter-constrained gain tuning with Optuna (beyond the thesis's hand tuning of 3.6.1)."""

from .problems import TuningProblem
from .study import TuneResult, evaluate, tune

__all__ = ["TuneResult", "TuningProblem", "evaluate", "tune"]
