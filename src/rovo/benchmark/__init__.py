"""The estimator benchmark (``rovo run estimators``): arms, motions, conditions, logs, protocol, scores, tables, figures.

One idea per module: :mod:`~rovo.benchmark.arms` (the arms and their MuJoCo
plants), :mod:`~rovo.benchmark.motions` (the motion of a log),
:mod:`~rovo.benchmark.conditions` (what goes wrong), :mod:`~rovo.benchmark.artefacts`
(logging artefacts), :mod:`~rovo.benchmark.simulation` (the closed loop that
writes a log), :mod:`~rovo.benchmark.metrics` (RMS and lag),
:mod:`~rovo.benchmark.protocol` (tune, score, time; the study's sizes),
:mod:`~rovo.benchmark.tables` and :mod:`~rovo.benchmark.figures`. The
experiment is :mod:`rovo.experiments.estimators`.
"""

from .artefacts import add_logging_artefacts
from .metrics import lag, rms_per_joint
from .protocol import FULL, QUICK, StudyConfig

__all__ = ["FULL", "QUICK", "StudyConfig", "add_logging_artefacts", "lag", "rms_per_joint"]
