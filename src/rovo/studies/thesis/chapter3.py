"""Shared set-up of the chapter-3 studies: the PUMA 2-DOF arm, its sensor and the study runner."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rovo.sim import metrics
from rovo.models import load
from rovo.logs.sensor import PositionSensor
from rovo._util.progress import ProgressCallback, silent
from rovo.sim import Trace, simulate

MODEL = "puma560-2dof"  # the arm of 3.5.1
DT = 0.004  # s, 250 Hz (3.6)
NOISE_STD_DEG = 0.0818  # deg, Appendix A
STEP_START_DEG = (90.0, 0.0)  # 3.6.2
STEP_TARGET_DEG = (140.0, -60.0)

deg = np.deg2rad


def puma():
    """The PUMA-560 2-DOF model of 3.5.1."""
    return load(MODEL)


def noisy_sensor(std_deg: float = NOISE_STD_DEG) -> PositionSensor:
    """Gaussian position noise of ``std_deg`` degrees."""
    return PositionSensor(float(deg(std_deg)))


def run_methods(model, setups: dict, seeds: Sequence[int], progress: ProgressCallback = silent, **common) -> dict[str, Trace]:
    """Simulate each method of ``setups`` over ``seeds`` as one batch.

    ``setups`` maps a method name to ``(controller, estimator, options)``;
    ``options`` are :func:`~rovo.sim.simulate` keywords of that method alone,
    ``common`` those shared by all. ``progress`` is told before each method
    the fraction of methods done and the method's name.
    """
    traces = {}
    for k, (name, (controller, estimator, options)) in enumerate(setups.items()):
        progress(k / len(setups), name)
        traces[name] = simulate(model, controller, estimator, seeds=seeds, **common, **options)
    return traces


def step_study_metrics(traces: dict[str, Trace]) -> dict[str, dict[str, np.ndarray]]:
    """Tracking and step-response metrics of each method's step response."""
    start, target = deg(np.array(STEP_START_DEG)), deg(np.array(STEP_TARGET_DEG))
    return {
        name: {**metrics.trace_metrics(tr), **metrics.step_metrics(tr, start, target)} for name, tr in traces.items()
    }
