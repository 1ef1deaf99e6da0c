"""The estimator benchmark (``rovo run estimators``): arms, motions, conditions, logs, protocol, scores, tables, figures.

One idea per module: :mod:`~rovo.studies.benchmark.arms` (the arms and their MuJoCo
plants), :mod:`~rovo.studies.benchmark.motions` (the motion of a log),
:mod:`~rovo.studies.benchmark.conditions` (what goes wrong; the logging artefacts are
:mod:`rovo.logs.artefacts`), :mod:`~rovo.studies.benchmark.simulation` (the closed loop that
writes a log), :mod:`~rovo.studies.benchmark.metrics` (RMS and lag),
:mod:`~rovo.studies.benchmark.protocol` (tune, score, time; the study's sizes),
:mod:`~rovo.studies.benchmark.tables` and :mod:`~rovo.studies.benchmark.figures`. The
experiment is :mod:`rovo.studies.estimators`.
"""

from rovo.studies.benchmark.metrics import lag, rms_per_joint
from rovo.studies.benchmark.protocol import FULL, QUICK, StudyConfig

__all__ = ["FULL", "QUICK", "StudyConfig", "lag", "rms_per_joint"]
