"""Effect of the sampling period on the observer, thesis 3.6.6 (Fig. 3.17).

The PD step of 3.6.2 without noise, PD + gravity with the reduced-order
observer (K = (100, 100), K_p = (1000, 750), K_d = (200, 150)), started with
the velocity error x̃(0) = (-5, 5)°/s of 3.6.3, at Δ = 4 ms (250 Hz) and
Δ = 0.25 ms (4 kHz), with the thesis's Euler update (3.4). With exact
positions the observer's only error after its initial transient is the
discretisation error of (3.4), which is of order Δ. The metrics include
``vel_est_rms_run_deg_s``, the estimate's RMS error over the whole run,
since after the first second both estimates are nearly exact.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rovo.sim import metrics
from rovo.control import PDGravity
from rovo.logs.sensor import PositionSensor
from rovo.observers import ReducedOrderObserver
from rovo._util.progress import ProgressCallback, silent
from rovo.sim.trajectories import Step
from rovo.studies import figures
from rovo.studies.thesis.chapter3 import STEP_START_DEG, STEP_TARGET_DEG, deg, puma, run_methods, step_study_metrics
from rovo.studies.thesis.pd_step import OBSERVER_ERROR_DEG_S
from rovo.studies.result import ExperimentResult, FigureSpec
from rovo.studies.study import Study

NAME = "step-size"
TITLE = "Observer convergence at 4 ms and 0.25 ms sampling (3.6.6)"
DURATION_S = 3.0
PERIODS = {"dt-4ms": 0.004, "dt-0.25ms": 0.00025}
SUMMARY = ("vel_est_rms_run_deg_s", "vel_est_rms_deg_s", "settling_time_s")  # the report's columns


def run(seeds: Sequence[int] = (0,), *, quick: bool = False, progress: ProgressCallback = silent) -> ExperimentResult:
    """Run the noise-free step at both periods (the seed only labels the run; ``quick`` changes nothing)."""
    model = puma()
    law = PDGravity(model, [1000.0, 750.0], [200.0, 150.0])
    observer = ReducedOrderObserver(model, [100.0, 100.0], "euler")
    setups = {name: (law, observer, {"dt": dt}) for name, dt in PERIODS.items()}
    traces = run_methods(
        model, setups, seeds, trajectory=Step(deg(np.array(STEP_TARGET_DEG))), duration=DURATION_S,
        q0=deg(np.array(STEP_START_DEG)), v_hat0=-deg(np.array(OBSERVER_ERROR_DEG_S)), sensor=PositionSensor(0.0), progress=progress,
    )
    table = step_study_metrics(traces)
    for name, tr in traces.items():
        table[name]["vel_est_rms_run_deg_s"] = metrics.rms(np.rad2deg(tr.v_hat - tr.v), tr.t, t_from=0.0)
    result = ExperimentResult(NAME, TITLE, list(seeds), traces, table, summary=SUMMARY)
    coarse, fine = result.median("dt-4ms", "vel_est_rms_run_deg_s"), result.median("dt-0.25ms", "vel_est_rms_run_deg_s")
    result.findings.append(
        "Over the run the observer's RMS velocity error is "
        + " and ".join(f"{c / f:.1f}x" for c, f in zip(coarse, fine))
        + " smaller at 0.25 ms than at 4 ms on joints one and two "
        + f"({fine[0]:.3g}, {fine[1]:.3g} against {coarse[0]:.3g}, {coarse[1]:.3g} deg/s)."
    )
    result.notes = __doc__.split("\n\n", 1)[1]
    result.figures = [
        FigureSpec("fig3_17_step_size_joint1.png", "Fig. 3.17: joint one, actual vs. observed velocity at 0.25 ms (a, b) and 4 ms (c, d)",
                   lambda r: figures.velocity_and_error({"0.25 ms": r.traces["dt-0.25ms"], "4 ms": r.traces["dt-4ms"]}, 0, "Observer convergence, joint one")),
    ]
    return result


#: This study, declared (:class:`rovo.studies.study.Study`); ``expected_s``: rough run time on one core: in processes the longest start first.
STUDY = Study(NAME, TITLE, run, expected_s=10)
