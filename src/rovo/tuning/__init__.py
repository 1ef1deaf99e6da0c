"""Tuning with Optuna: chatter-constrained controller gains (beyond the thesis's hand tuning of 3.6.1), and any registered estimator's parameters on logs with a known velocity."""

from rovo.tuning.estimators import EstimatorTuning, score_estimator, tune_estimator
from rovo.tuning.problems import TuningProblem
from rovo.tuning.study import TuneResult, evaluate, tune

__all__ = ["EstimatorTuning", "TuneResult", "TuningProblem", "evaluate", "score_estimator", "tune", "tune_estimator"]
