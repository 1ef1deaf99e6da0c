"""Adaptive observer-controller against Slotine–Li, thesis 4.4 (Table 4.1, Figs. 4.1–4.6).

The PUMA-560 2-DOF arm of 4.4.1 carries a payload a9 = 1.25 kg that both
controllers treat as unknown (â9(0) = 0, γ = 5), on the quintic (3.10) from
q(0) = q_d(0), set points every 12 ms (4.4.4), 250 Hz, 0.0818° position
noise, K_p = (500, 500), K_d = (50, 50). Methods:

* ``observer`` — the adaptive observer-controller (4.11)–(4.13) with the
  recommended parameter law (``law="decorrelated"``: regressor one sample
  earlier, unbiased under noise) and projection of â9 onto [0, 5] kg;
  K = (30, 20), x̂(0) = (10, -10)°/s.
* ``observer-published`` — the same with the thesis's discrete law (every
  factor at i - 1, sign of the Y_obsᵀx̂ term as (4.10) requires) and no
  projection. Under noise its estimate drifts (see ``adaptive-noise``); a
  run whose loop diverges is reported as such.
* ``slotine-li`` — Slotine–Li with the filtered difference K_f = (30, 20),
  the filtered position in the control law (the variant whose numbers match
  Table 4.1).
* ``slotine-li-raw-position`` — the same with the raw measured position.

Table 4.1's "∞-norms" are the maxima after the first second, its
"‖τ‖₁" the mean |τ| after the first second.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rovo.sim import metrics
from rovo.control import AdaptiveTracking
from rovo.models import load
from rovo.observers import AdaptiveObserver, ParameterAdaptation, SlotineLiAdaptation
from rovo._util.progress import ProgressCallback, silent
from rovo.sim import Trace, simulate
from rovo.sim.trajectories import HeldSetPoints, quintic_test_trajectory
from rovo.studies import figures
from rovo.studies.thesis.chapter3 import DT, deg, noisy_sensor
from rovo.studies.methods import simulate_methods
from rovo.studies.result import ExperimentResult, FigureSpec, ThesisValue, nan_where_diverged
from rovo.studies.study import Study, Tunable

NAME = "adaptive"
MODEL = "puma560-2dof-payload"  # 4.4.1, the payload mass unknown
TITLE = "Adaptive observer-controller vs. Slotine-Li with an unknown payload (4.4)"
DURATION_S = 6.0
SET_POINT_PERIOD_S = 0.012
A9_TRUE_KG = 1.25
A9_BOUNDS_KG = (0.0, 5.0)
GAMMA = 5.0
OBSERVER_V0_DEG_S = (10.0, -10.0)
SUMMARY = ("pos_err_max_deg", "vel_err_max_deg_s", "torque_mean_nm", "a9_final_kg", "chatter_nm")  # the report's columns

_PROPOSED = [
    ("pos_err_max_deg", (0.3, 0.4)),
    ("vel_err_max_deg_s", (0.63, 1.7)),
    ("torque_mean_nm", (27.0, 6.4)),
    ("a9_final_kg", (A9_TRUE_KG,)),
]
_SLOTINE_LI = [("pos_err_max_deg", (1.8, 3.4)), ("vel_err_max_deg_s", (2.5, 5.2)), ("torque_mean_nm", (29.0, 6.5))]
THESIS = (
    [ThesisValue(m, k, v, "Table 4.1 (proposed)") for m in ("observer", "observer-published") for k, v in _PROPOSED]
    + [ThesisValue("slotine-li", k, v, "Table 4.1 (Slotine-Li)") for k, v in _SLOTINE_LI]
)


def observer_controller(model, trajectory, *, law: str, gamma=GAMMA, K=(30.0, 20.0), projected: bool = True):
    """The adaptive observer-controller's estimator for ``law`` (set points held every 12 ms)."""
    bounds = A9_BOUNDS_KG if projected else None
    held = HeldSetPoints(trajectory, SET_POINT_PERIOD_S)
    return AdaptiveObserver(model, K, gamma, discretisation="euler", law=law, bounds=bounds, reference=held)


@nan_where_diverged
def adaptive_metrics(trace: Trace, model) -> dict[str, np.ndarray]:
    """Table 4.1's metrics and the payload estimate's final, minimum and maximum value, per seed.

    Also ``H_hat_min_eig``: the smallest eigenvalue of Ĥ(q) along the run,
    so that Remark 2's requirement Ĥ ≻ 0 can be checked. Runs that
    diverged get NaN.
    """
    table = metrics.trace_metrics(trace)
    a9 = trace.extras["a_hat"][..., 0]
    theta = model.parameterisation.with_unknown(trace.extras["a_hat"])
    eig = np.linalg.eigvalsh(model.with_theta(theta).H(trace.q_meas))[..., 0]
    table.update(
        a9_final_kg=a9[:, -1:], a9_min_kg=a9.min(axis=1, keepdims=True), a9_max_kg=a9.max(axis=1, keepdims=True),
        H_hat_min_eig=eig.min(axis=1, keepdims=True),
    )
    return table


_OBSERVER_GAINS = {"K": (30.0, 20.0), "K_p": (500.0, 500.0), "K_d": (50.0, 50.0), "gamma": (GAMMA,)}
_SLOTINE_LI_GAINS = {"K_f": (30.0, 20.0), "K_p": (500.0, 500.0), "K_d": (50.0, 50.0), "gamma": (GAMMA,)}
GAINS = {
    "observer": _OBSERVER_GAINS,
    "observer-published": _OBSERVER_GAINS,
    "slotine-li": _SLOTINE_LI_GAINS,
    "slotine-li-raw-position": _SLOTINE_LI_GAINS,
}


def estimator(method: str, gains: dict):
    """The estimator of ``method`` with ``gains``: the adaptive observer-controller or Slotine-Li's adaptation."""
    model, trajectory = load(MODEL), quintic_test_trajectory()
    if method.startswith("observer"):
        published = method == "observer-published"
        return observer_controller(model, trajectory, law="euler" if published else "decorrelated",
                                   gamma=gains["gamma"], K=gains["K"], projected=not published)
    held = HeldSetPoints(trajectory, SET_POINT_PERIOD_S)
    return SlotineLiAdaptation(ParameterAdaptation(model, gains["gamma"]), gains["K_f"], held, method == "slotine-li")


def simulate_method(method: str, gains: dict, seeds: Sequence[int]) -> Trace:
    """One method of the study with the given gains (keys as in ``GAINS``), over ``seeds`` as one batch."""
    model, trajectory = load(MODEL), quintic_test_trajectory()
    held = HeldSetPoints(trajectory, SET_POINT_PERIOD_S)
    law = AdaptiveTracking(model, gains["K_p"], gains["K_d"])
    v_hat0 = deg(np.array(OBSERVER_V0_DEG_S)) if method.startswith("observer") else None
    return simulate(model, law, estimator(method, gains), trajectory, reference=held, dt=DT, duration=DURATION_S, q0=trajectory(0.0).q,
                    v_hat0=v_hat0, sensor=noisy_sensor(), seeds=seeds, allow_divergence=True)


def method_metrics(trace: Trace) -> dict[str, np.ndarray]:
    """Table 4.1's metrics of one method's batch."""
    return adaptive_metrics(trace, load(MODEL))


def findings(result: ExperimentResult) -> list[str]:
    """Per method: the largest position error after 1 s and the final â9, medians over the seeds that did not diverge.

    A method whose loop diverged on some seeds says on how many; one that
    diverged on every seed says that alone, having no number to give.
    """
    out = []
    for name, table in result.metrics.items():
        n_div, n = result.diverged_seeds(name), len(result.seeds)
        if n_div == n:  # no number to give
            out.append(f"{name}: the loop diverged on every seed ({n} of {n})." if n > 1
                       else f"{name}: the loop diverged (seed {result.seeds[0]}).")
            continue
        a9 = np.nanmedian(table["a9_final_kg"])
        err = np.nanmedian(table["pos_err_max_deg"], axis=0)
        out.append(
            f"{name}: max position error after 1 s {err[0]:.2f}°, {err[1]:.2f}°; final â9 {a9:.2f} kg (true 1.25)"
            + (f"; the loop diverged on {n_div} of {n} seeds" if n_div else "")
            + "."
        )
    return out


def run(seeds: Sequence[int] = (0,), *, quick: bool = False, progress: ProgressCallback = silent) -> ExperimentResult:
    """Run the four methods over ``seeds`` (``quick`` changes nothing: the study takes seconds)."""
    traces = simulate_methods(GAINS, simulate_method, seeds, progress)
    result = ExperimentResult(NAME, TITLE, list(seeds), traces, {k: method_metrics(tr) for k, tr in traces.items()}, THESIS,
                              summary=SUMMARY)
    result.findings += findings(result)
    result.notes = __doc__.split("\n\n", 1)[1]
    result.figures = figures.numbered_joint_responses(
        4, 1, [("observer", "Adaptive observer-controller"), ("slotine-li", "Slotine-Li")], tracking=True) + [
        FigureSpec("fig4_5_torques.png", "Fig. 4.5: applied torques",
                   lambda r: figures.torques({k: r.traces[k] for k in ("observer", "slotine-li")}, "Applied torques")),
        FigureSpec("fig4_6_payload_estimate.png", "Fig. 4.6: payload estimate â9(t) (dashed: true 1.25 kg; ×: where a run diverged)",
                   lambda r: figures.parameter_estimate(r.traces, 0, A9_TRUE_KG, "Payload estimate a9 (kg)")),
    ]
    return result


#: This study, declared (:class:`rovo.studies.study.Study`).
STUDY = Study(NAME, TITLE, run, tuning=Tunable(GAINS, simulate_method, method_metrics, "pos_err_mean_deg", np.inf, MODEL, DT,
                                                 estimator))
