"""The gains of the PUMA-560 experiments, thesis 3.7, run in simulation.

* ``p2p-3.7.1`` — the step of 3.6.2 with PD + gravity and the observer,
  K = 100, K_p = (1000, 750), K_d = (200, 150), from rest (x̂(0) = 0).
* ``tracking-3.7.2`` — the quintic (3.10) with the law (3.8) and the
  observer, K = 100, K_p = 500, K_d = 2√500, set points every 12 ms, started
  on the trajectory.
* ``adaptive-4.5`` — the adaptive observer-controller of 4.4 (recommended
  law, â9 projected onto [0, 5] kg, â9(0) = 0) with the experiment's gains
  K = 100, γ = 1.5, K_p = 500, K_d = 50, on the 4.4.1 model with its
  1.25 kg payload.

Both at 250 Hz with 0.0818° position noise and the torque saturated at the
PUMA's limits (156, 63.3) N m, as on the real arm. The thesis reports them as
stable with errors below 1° after the transient.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rovo.sim import metrics
from rovo.control import AdaptiveTracking, ModelBasedTracking, PDGravity
from rovo.models import load
from rovo._util.progress import ProgressCallback, silent
from rovo.observers import ReducedOrderObserver
from rovo.sim.trajectories import HeldSetPoints, Step, quintic_test_trajectory
from rovo.studies import figures
from rovo.studies.thesis.chapter3 import DT, STEP_START_DEG, STEP_TARGET_DEG, deg, noisy_sensor, puma, step_study_metrics
from rovo.studies.thesis.adaptive import adaptive_metrics, observer_controller
from rovo.studies.result import ExperimentResult
from rovo.sim import simulate
from rovo.studies.study import Study

NAME = "hardware-gains"
TITLE = "The PUMA-560 experiment gains in simulation (3.7)"
SET_POINT_PERIOD_S = 0.012
SUMMARY = ("pos_err_max_deg", "pos_err_mean_deg", "chatter_nm")  # the report's columns


def run(seeds: Sequence[int] = (0,), *, quick: bool = False, progress: ProgressCallback = silent) -> ExperimentResult:
    """Run each gain set over ``seeds`` (``quick`` changes nothing: the study takes seconds)."""
    model, sensor = puma(), noisy_sensor()
    progress(0.0, "p2p-3.7.1")
    observer = ReducedOrderObserver(model, [100.0, 100.0], "euler")
    p2p = simulate(
        model, PDGravity(model, [1000.0, 750.0], [200.0, 150.0]), observer, Step(deg(np.array(STEP_TARGET_DEG))),
        dt=DT, duration=3.0, q0=deg(np.array(STEP_START_DEG)), sensor=sensor, seeds=seeds, saturate=True,
    )
    progress(1 / 3, "tracking-3.7.2")
    trajectory = quintic_test_trajectory()
    kd = 2.0 * np.sqrt(500.0)
    tracking = simulate(
        model, ModelBasedTracking(model, [500.0, 500.0], [kd, kd]), observer, trajectory,
        reference=HeldSetPoints(trajectory, SET_POINT_PERIOD_S), dt=DT, duration=6.0, q0=trajectory(0.0).q,
        sensor=sensor, seeds=seeds, saturate=True,
    )
    progress(2 / 3, "adaptive-4.5")
    payload_arm = load("puma560-2dof-payload")
    adaptive = simulate(
        payload_arm, AdaptiveTracking(payload_arm, [500.0, 500.0], [50.0, 50.0]),
        observer_controller(payload_arm, trajectory, law="decorrelated", gamma=1.5, K=(100.0, 100.0)), trajectory,
        reference=HeldSetPoints(trajectory, SET_POINT_PERIOD_S), dt=DT, duration=6.0, q0=trajectory(0.0).q,
        sensor=sensor, seeds=seeds, saturate=True,
    )
    traces = {"p2p-3.7.1": p2p, "tracking-3.7.2": tracking, "adaptive-4.5": adaptive}
    table = {
        **step_study_metrics({"p2p-3.7.1": p2p}),
        "tracking-3.7.2": metrics.trace_metrics(tracking),
        "adaptive-4.5": adaptive_metrics(adaptive, payload_arm),
    }
    result = ExperimentResult(NAME, TITLE, list(seeds), traces, table, summary=SUMMARY)
    for name in traces:
        worst = result.median(name, "pos_err_max_deg")
        verdict = "below" if np.all(worst < 1.0) else "not below"
        result.findings.append(
            f"{name}: largest position error after 1 s {worst[0]:.2f}°, {worst[1]:.2f}° ({verdict} the thesis's 1°); "
            f"chatter {result.median(name, 'chatter_nm')[0]:.1f}, {result.median(name, 'chatter_nm')[1]:.1f} N m."
        )
    result.notes = __doc__.split("\n\n", 1)[1]
    result.figures = [
        figures.joint_response_spec(f"hw_{name}_joint{j + 1}.png", f"{name}, joint {j + 1}", name, j,
                                    f"{name}: joint {j + 1}", tracking=tr)
        for name, tr in (("p2p-3.7.1", False), ("tracking-3.7.2", True), ("adaptive-4.5", True)) for j in range(2)
    ]
    return result


#: This study, declared (:class:`rovo.studies.study.Study`).
STUDY = Study(NAME, TITLE, run)
