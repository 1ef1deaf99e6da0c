"""Point-to-point PD control, thesis 3.6.2–3.6.3 (Figs. 3.3–3.6).

A step from (90, 0)° to (140, -60)° under 0.0818° position noise at 250 Hz:
PD + gravity with a filtered difference (K_f = (20, 20), K_p = (200, 150),
K_d = (28.3, 24.5)) against PD + gravity with the reduced-order observer
(K = (20, 20), K_p = (500, 300), K_d = (75, 35)) started with the velocity
error x̃(0) = (-5, 5)°/s, i.e. x̂(0) = (5, -5)°/s. The thesis prints no
numbers for this study, only that the observer loop responds faster with
less chatter. Torques are not saturated (the thesis's simulations do not
mention the PUMA's limits; the initial PD torque exceeds them).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rovo.control import PDGravity
from rovo.models import load
from rovo.observers import FilteredDifference, ReducedOrderObserver
from rovo.sim.trajectories import Step
from rovo.studies import figures
from rovo._util.progress import ProgressCallback, silent
from rovo.sim import Trace, simulate
from rovo.studies.thesis.chapter3 import DT, MODEL, STEP_START_DEG, STEP_TARGET_DEG, deg, noisy_sensor, step_study_metrics
from rovo.studies.methods import simulate_methods
from rovo.studies.result import ExperimentResult, nan_where_diverged
from rovo.studies.study import Study, Tunable

NAME = "pd-step"
TITLE = "Point-to-point PD control: filtered difference vs. observer (3.6.2-3.6.3)"
DURATION_S = 3.0
OBSERVER_ERROR_DEG_S = (-5.0, 5.0)  # x~(0) = x(0) - x^(0)
SUMMARY = ("settling_time_s", "overshoot_deg", "chatter_nm", "vel_est_rms_deg_s")  # the report's columns


GAINS = {
    "filtered-pd": {"K_f": (20.0, 20.0), "K_p": (200.0, 150.0), "K_d": (28.3, 24.5)},
    "observer-pd": {"K": (20.0, 20.0), "K_p": (500.0, 300.0), "K_d": (75.0, 35.0)},
}


def estimator(method: str, gains: dict):
    """The estimator of ``method`` with ``gains``: the filtered difference or the thesis observer (Euler)."""
    model = load(MODEL)
    if method == "filtered-pd":
        return FilteredDifference(model.n_dof, gains["K_f"])
    return ReducedOrderObserver(model, gains["K"], "euler")


def simulate_method(method: str, gains: dict, seeds: Sequence[int]) -> Trace:
    """One loop of the study with the given gains (keys as in ``GAINS``), over ``seeds`` as one batch."""
    model = load(MODEL)
    law = PDGravity(model, gains["K_p"], gains["K_d"])
    v_hat0 = None if method == "filtered-pd" else -deg(np.array(OBSERVER_ERROR_DEG_S))
    return simulate(model, law, estimator(method, gains), Step(deg(np.array(STEP_TARGET_DEG))), dt=DT, duration=DURATION_S,
                    q0=deg(np.array(STEP_START_DEG)), v_hat0=v_hat0, sensor=noisy_sensor(), seeds=seeds,
                    allow_divergence=True)


@nan_where_diverged
def method_metrics(trace: Trace) -> dict[str, np.ndarray]:
    """Tracking and step metrics of one loop's batch (NaN for diverged runs)."""
    return step_study_metrics({"m": trace})["m"]


def run(seeds: Sequence[int] = (0,), *, quick: bool = False, progress: ProgressCallback = silent) -> ExperimentResult:
    """Run both loops over ``seeds`` as one batch each (``quick`` changes nothing: the study takes seconds)."""
    traces = simulate_methods(GAINS, simulate_method, seeds, progress)
    result = ExperimentResult(NAME, TITLE, list(seeds), traces, {k: method_metrics(tr) for k, tr in traces.items()}, summary=SUMMARY)
    filt, obs = result.median("filtered-pd", "settling_time_s"), result.median("observer-pd", "settling_time_s")
    faster = "settles faster" if np.all(obs < filt) else "does not settle faster on every joint"
    result.findings.append(
        f"The observer loop {faster}: 2 % settling {obs[0]:.2f} s and {obs[1]:.2f} s against "
        f"{filt[0]:.2f} s and {filt[1]:.2f} s with the filtered difference."
    )
    chat_f, chat_o = result.median("filtered-pd", "chatter_nm"), result.median("observer-pd", "chatter_nm")
    result.findings.append(
        f"Torque chatter: {chat_o[0]:.1f}, {chat_o[1]:.1f} N m with the observer against "
        f"{chat_f[0]:.1f}, {chat_f[1]:.1f} N m with the filtered difference (limit 6.2, 2.5 N m)."
    )
    result.notes = __doc__.split("\n\n", 1)[1]
    result.figures = figures.numbered_joint_responses(
        3, 3, [("filtered-pd", "Numerical differentiation + PD"), ("observer-pd", "Observer + PD")], tracking=False,
        title_suffix=" step response")
    return result


#: This study, declared (:class:`rovo.studies.study.Study`).
STUDY = Study(NAME, TITLE, run, tuning=Tunable(GAINS, simulate_method, method_metrics, "settling_time_s", DURATION_S, MODEL, DT,
                                                 estimator))
