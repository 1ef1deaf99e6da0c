"""Trajectory tracking, thesis 3.6.4–3.6.5 (Tables 3.2 and 3.3, Figs. 3.7–3.12).

Computed torque with a filtered difference (K_f = (10, 20), K_p = (80, 100),
K_d = (18, 20)) against the model-based law (3.8) with the reduced-order
observer (K = (2.0, 1.5), K_p = (1000, 300), K_d = (120, 30)), on the quintic
(3.10) from an initial error of (-5, -5)°, with 0.0818° position noise at
250 Hz. The observer uses the thesis's Euler update (3.4). The desired
trajectory is handed to the controllers at every sample (the 12 ms set
points of 3.5.2 belong to the hardware runs: held set points would add a
lag of up to 0.7° that Table 3.3's 0.011° rules out).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rovo.sim import metrics
from rovo.control import ComputedTorque, ModelBasedTracking
from rovo.models import load
from rovo.observers import FilteredDifference, ReducedOrderObserver
from rovo.sim.trajectories import quintic_test_trajectory
from rovo.studies import figures
from rovo._util.progress import ProgressCallback, silent
from rovo.sim import Trace, simulate
from rovo.studies.thesis.chapter3 import DT, MODEL, deg, noisy_sensor
from rovo.studies.methods import simulate_methods
from rovo.studies.result import ExperimentResult, FigureSpec, ThesisValue, nan_where_diverged
from rovo.studies.study import Study, Tunable

NAME = "tracking"
TITLE = "Trajectory tracking: computed torque vs. observer-based control (3.6.4-3.6.5)"
DURATION_S = 6.0
INITIAL_ERROR_DEG = (-5.0, -5.0)
SUMMARY = ("pos_err_mean_deg", "vel_err_mean_deg_s", "chatter_nm")  # the report's columns

THESIS = [
    ThesisValue("computed-torque", "pos_err_mean_deg", (0.59, 0.32), "Table 3.2"),
    ThesisValue("computed-torque", "vel_err_mean_deg_s", (0.96, 0.55), "Table 3.2"),
    ThesisValue("observer", "pos_err_mean_deg", (0.011, 0.015), "Table 3.3"),
    ThesisValue("observer", "vel_err_mean_deg_s", (0.12, 0.20), "Table 3.3"),
]


GAINS = {
    "computed-torque": {"K_f": (10.0, 20.0), "K_p": (80.0, 100.0), "K_d": (18.0, 20.0)},
    "observer": {"K": (2.0, 1.5), "K_p": (1000.0, 300.0), "K_d": (120.0, 30.0)},
}


def build(model, method: str, gains: dict):
    """Controller and estimator of ``method`` with ``gains`` (keys as in ``GAINS``)."""
    if method == "computed-torque":
        return ComputedTorque(model, gains["K_p"], gains["K_d"]), FilteredDifference(model.n_dof, gains["K_f"])
    return ModelBasedTracking(model, gains["K_p"], gains["K_d"]), ReducedOrderObserver(model, gains["K"], "euler")


def estimator(method: str, gains: dict):
    """The estimator of ``method`` with ``gains``."""
    return build(load(MODEL), method, gains)[1]


def simulate_method(method: str, gains: dict, seeds: Sequence[int]) -> Trace:
    """One method of the study with the given gains, over ``seeds`` as one batch."""
    model, trajectory = load(MODEL), quintic_test_trajectory()
    controller, estimator = build(model, method, gains)
    q0 = trajectory(0.0).q + deg(np.array(INITIAL_ERROR_DEG))
    return simulate(model, controller, estimator, trajectory, dt=DT, duration=DURATION_S, q0=q0,
                    sensor=noisy_sensor(), seeds=seeds, allow_divergence=True)


@nan_where_diverged
def method_metrics(trace: Trace) -> dict[str, np.ndarray]:
    """The metrics of one method's batch (NaN for diverged runs)."""
    return metrics.trace_metrics(trace)


def run(seeds: Sequence[int] = (0,), *, quick: bool = False, progress: ProgressCallback = silent) -> ExperimentResult:
    """Run both methods over ``seeds`` as one batch each (``quick`` changes nothing: the study takes seconds)."""
    traces = simulate_methods(GAINS, simulate_method, seeds, progress)
    result = ExperimentResult(NAME, TITLE, list(seeds), traces, {k: method_metrics(tr) for k, tr in traces.items()}, THESIS,
                              summary=SUMMARY)
    ratio = result.median("computed-torque", "pos_err_mean_deg") / result.median("observer", "pos_err_mean_deg")
    result.findings.append(
        "The observer loop's mean position error is "
        + " and ".join(f"{r:.0f}x" for r in ratio)
        + " below computed torque's on joints one and two."
    )
    result.notes = __doc__.split("\n\n", 1)[1]
    result.figures = [
        figures.joint_response_spec("fig3_7_ct_joint1.png", "Fig. 3.7: computed torque, joint one", "computed-torque", 0,
                                    "Numerical differentiation + computed torque: joint one", tracking=True),
        figures.joint_response_spec("fig3_8_ct_joint2.png", "Fig. 3.8: computed torque, joint two", "computed-torque", 1,
                                    "Numerical differentiation + computed torque: joint two", tracking=True),
        FigureSpec("fig3_9_ct_velocity_error.png", "Fig. 3.9: actual minus filtered-difference velocity",
                   lambda r: figures.estimate_error({"filtered difference": r.traces["computed-torque"]}, title="Actual - estimated velocity (computed torque)")),
        figures.joint_response_spec("fig3_10_observer_joint1.png", "Fig. 3.10: observer-based control, joint one", "observer", 0,
                                    "Observer + model-based control: joint one", tracking=True),
        figures.joint_response_spec("fig3_11_observer_joint2.png", "Fig. 3.11: observer-based control, joint two", "observer", 1,
                                    "Observer + model-based control: joint two", tracking=True),
        FigureSpec("fig3_12_observer_velocity_error.png", "Fig. 3.12: actual minus observed velocity",
                   lambda r: figures.estimate_error({"observer": r.traces["observer"]}, title="Actual - observed velocity (observer control)")),
    ]
    return result


#: This study, declared (:class:`rovo.studies.study.Study`).
STUDY = Study(NAME, TITLE, run, tuning=Tunable(GAINS, simulate_method, method_metrics, "pos_err_mean_deg", np.inf, MODEL, DT,
                                                 estimator))
