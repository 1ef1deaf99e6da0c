"""Contact force control with the force-compensated observer against Hogan, thesis 5.4 (Table 5.1, Figs. 5.1–5.8).

The planar 3-DOF PUMA subset of 5.4.1 follows the truncated ellipse of
5.4.2 (one period, 10 s) from (0.3, 0.0) m with a 4° orientation error
(elbow up, q2 > 0), against a frictionless wall at x = 0.65 m of stiffness
10⁴ N/m; the virtual point 1.96 mm inside the wall asks for 19.6 N. Position
noise 0.082°, 400 Hz, an ideal force sensor. Methods:

* ``observer`` — the force-compensated reduced-order observer (5.5),
  K = (2, 2, 2), with the contact force controller (5.6),
  G = (500, 500, 100), B = (50, 50, 20);
* ``hogan`` — Hogan's impedance controller (5.4.4) on a filtered
  difference, K_f = 100 I, M = 0.15 I, B = (2, 12, 38), G = (1, 35, 350).

Metrics (the thesis's "1-norm" read as the mean over the whole run, no
transient excluded in chapter 5): ``pos_err_mean_mm`` and
``vel_err_mean_mm_s`` are the mean Euclidean norms of the tool's (x, y)
position and velocity errors against the virtual trajectory;
``force_err_mean_n`` is the mean |f - 19.6 N| over the window where the
virtual trajectory is inside the wall; ``force_settle_time_s`` runs from the
first contact until the force stays within ±10 % of 19.6 N to the end of
that window; ``torque_mean_nm`` and ``chatter_nm`` per joint;
``vel_est_rms_mm_s`` is the RMS of the estimated minus the actual tool
velocity (x, y).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np

from rovo.sim import metrics
from rovo.control import ContactForceControl, HoganImpedance
from rovo.sim.environment import Wall
from rovo.models import load
from rovo.logs.sensor import PositionSensor
from rovo.observers import FilteredDifference, ReducedOrderObserver
from rovo._util.progress import ProgressCallback, silent
from rovo.sim import Trace, simulate
from rovo.sim.trajectories import TruncatedEllipse
from rovo.studies.figures import panel_figure, zorder
from rovo.studies.methods import simulate_methods
from rovo.studies.result import ExperimentResult, FigureSpec, ThesisValue, nan_where_diverged
from rovo.studies.study import Study, Tunable

NAME = "force"
MODEL = "puma560-3dof-planar"  # 5.4.1
TITLE = "Contact force control: force-compensated observer vs. Hogan's impedance control (5.4)"
DT = 1.0 / 400.0
DURATION_S = 10.0
NOISE_STD_DEG = 0.082
START = (0.3, 0.0)
ORIENTATION_ERROR_DEG = 4.0
DESIRED_FORCE_N = 19.6
SETTLE_BAND = 0.10
SUBSTEPS = 8  # halving the sub-step changes the contact force by well under 1 % (tests/control/test_force.py)
QUICK_SUBSTEPS = 4  # run(quick=True): half the work, for a first look

THESIS = [
    ThesisValue("hogan", "pos_err_mean_mm", (7.0,), "Table 5.1"),
    ThesisValue("hogan", "vel_err_mean_mm_s", (3.0,), "Table 5.1"),
    ThesisValue("hogan", "force_err_mean_n", (56.3,), "Table 5.1"),
    ThesisValue("hogan", "torque_mean_nm", (30.6, 7.9, 3.4), "Table 5.1"),
    ThesisValue("observer", "pos_err_mean_mm", (1.4,), "Table 5.1"),
    ThesisValue("observer", "vel_err_mean_mm_s", (4.4,), "Table 5.1"),
    ThesisValue("observer", "force_err_mean_n", (21.2,), "Table 5.1"),
    ThesisValue("observer", "torque_mean_nm", (17.3, 4.3, 2.4), "Table 5.1"),
    ThesisValue("observer", "force_settle_time_s", (1.5,), "5.4.3 (about)"),
]


GAINS = {
    "observer": {"K": (2.0, 2.0, 2.0), "G": (500.0, 500.0, 100.0), "B": (50.0, 50.0, 20.0)},
    "hogan": {"K_f": (100.0, 100.0, 100.0), "M": (0.15, 0.15, 0.15), "B": (2.0, 12.0, 38.0), "G": (1.0, 35.0, 350.0)},
}


def build(model, method: str, gains: dict):
    """Controller and estimator of ``method`` with ``gains`` (keys as in ``GAINS``)."""
    if method == "observer":
        return ContactForceControl(model, gains["G"], gains["B"]), ReducedOrderObserver(model, gains["K"], "euler")
    return HoganImpedance(model, gains["M"], gains["B"], gains["G"]), FilteredDifference(model.n_dof, gains["K_f"])


def estimator(method: str, gains: dict):
    """The estimator of ``method`` with ``gains``."""
    return build(load(MODEL), method, gains)[1]


def simulate_method(method: str, gains: dict, seeds: Sequence[int], *, substeps: int = SUBSTEPS) -> Trace:
    """One method of the study with the given gains, over ``seeds`` as one batch (RK4 ``substeps`` per sample)."""
    model = load(MODEL)
    controller, estimator = build(model, method, gains)
    q0 = model.inverse_kinematics([*START, np.deg2rad(ORIENTATION_ERROR_DEG)], elbow="up")
    return simulate(model, controller, estimator, TruncatedEllipse(), dt=DT, duration=DURATION_S, q0=q0,
                    sensor=PositionSensor(float(np.deg2rad(NOISE_STD_DEG))), seeds=seeds, environment=Wall(),
                    substeps=substeps, allow_divergence=True)


def method_metrics(trace: Trace) -> dict[str, np.ndarray]:
    """Table 5.1's metrics of one method's batch."""
    return force_metrics(trace, load(MODEL), TruncatedEllipse())


def settle_time(t, force, window, desired=DESIRED_FORCE_N, band=SETTLE_BAND) -> np.ndarray:
    """Time from first contact until ``force`` stays within ``band`` of ``desired`` to the end of ``window``.

    ``force`` is ``(B, N)``; NaN where there is no contact or the force is
    outside the band at the window's end.
    """
    out = np.full(force.shape[0], np.nan)
    end = np.flatnonzero(window)[-1]
    for b, f in enumerate(force):
        touching = np.flatnonzero(f[: end + 1] > 0)
        if touching.size == 0:
            continue
        first = touching[0]
        outside = np.abs(f[first : end + 1] - desired) > band * desired
        if outside[-1]:
            continue
        last_out = np.flatnonzero(outside)
        settled = first if last_out.size == 0 else first + last_out[-1] + 1
        out[b] = t[settled] - t[first]
    return out


@nan_where_diverged
def force_metrics(trace: Trace, model, trajectory: TruncatedEllipse) -> dict[str, np.ndarray]:
    """The metrics of Table 5.1 (module docstring), per seed."""
    pose = model.forward_kinematics(trace.q)
    xdot = np.einsum("...ij,...j->...i", model.jacobian(trace.q), trace.v)
    xdot_hat = np.einsum("...ij,...j->...i", model.jacobian(trace.q_meas), trace.v_hat)
    force = trace.extras["f_ext"][..., 0]
    window = trajectory.in_wall(trace.t)
    pos_err = np.linalg.norm(pose[..., :2] - trace.q_ref[:, :2], axis=-1) * 1e3
    vel_err = np.linalg.norm(xdot[..., :2] - trace.v_ref[:, :2], axis=-1) * 1e3
    est_err = np.linalg.norm(xdot_hat[..., :2] - xdot[..., :2], axis=-1) * 1e3
    table = {
        "pos_err_mean_mm": pos_err.mean(axis=-1, keepdims=True),
        "vel_err_mean_mm_s": vel_err.mean(axis=-1, keepdims=True),
        "force_err_mean_n": np.abs(force[:, window] - DESIRED_FORCE_N).mean(axis=-1, keepdims=True),
        "force_settle_time_s": settle_time(trace.t, force, window)[:, None],
        "torque_mean_nm": metrics.mean_abs(trace.tau, trace.t, t_from=0.0),
        "chatter_nm": metrics.chatter(trace.tau, trace.t, trace.dt),
        "vel_est_rms_mm_s": np.sqrt(np.mean(est_err**2, axis=-1, keepdims=True)),
    }
    return table


def run(seeds: Sequence[int] = (0,), *, quick: bool = False, progress: ProgressCallback = silent) -> ExperimentResult:
    """Run both methods over ``seeds``; ``quick`` halves the plant's sub-steps (``QUICK_SUBSTEPS``)."""
    model, trajectory, wall = load(MODEL), TruncatedEllipse(), Wall()
    substeps = QUICK_SUBSTEPS if quick else SUBSTEPS
    traces = simulate_methods(GAINS, functools.partial(simulate_method, substeps=substeps), seeds, progress)
    result = ExperimentResult(NAME, TITLE, list(seeds), traces, {k: method_metrics(tr) for k, tr in traces.items()}, THESIS)
    med = result.finite_median
    ratio = med("hogan", "force_err_mean_n")[0] / med("observer", "force_err_mean_n")[0]
    settle = med("observer", "force_settle_time_s")[0]
    result.findings += [
        f"Observer: the contact force settles within ±10 % of 19.6 N {settle:.2f} s after first contact and stays there "
        f"until the trajectory leaves the wall" if np.isfinite(settle) else "Observer: the contact force does not settle within ±10 % of 19.6 N.",
        f"Mean force error in the wall window: {med('observer', 'force_err_mean_n')[0]:.2f} N with the observer, "
        f"{med('hogan', 'force_err_mean_n')[0]:.2f} N with Hogan ({ratio:.1f}x).",
        "Mean |torque| per joint: observer " + ", ".join(f"{x:.1f}" for x in med("observer", "torque_mean_nm"))
        + " N m; Hogan " + ", ".join(f"{x:.1f}" for x in med("hogan", "torque_mean_nm")) + " N m.",
    ]
    if quick:
        result.findings.append(f"Quick run: {QUICK_SUBSTEPS} RK4 sub-steps per sample instead of {SUBSTEPS}.")
    result.notes = __doc__.split("\n\n", 1)[1]
    result.figures = [
        FigureSpec("fig5_1_path.png", "Fig. 5.1a/5.5a: tool path against the virtual trajectory and the wall",
                   lambda r: _path_figure(r, model, wall)),
        FigureSpec("fig5_1c_contact.png", "Fig. 5.1c/5.5c: contact detail (x against time)",
                   lambda r: _contact_figure(r, model, wall, trajectory)),
        FigureSpec("fig5_1b_orientation.png", "Fig. 5.1b/5.5b: tool orientation",
                   lambda r: panel_figure("Tool orientation", [("phi (deg)", [(r.traces[m].t, np.rad2deg(model.forward_kinematics(r.traces[m].q[0])[:, 2]), m, s) for m, s in (("observer", "b-"), ("hogan", "r-"))])])),
        FigureSpec("fig5_2_force.png", "Fig. 5.2a/5.6a: contact force against the desired 19.6 N",
                   lambda r: panel_figure("Contact force", [("f_x (N)", [(r.traces["observer"].t, np.full_like(r.traces["observer"].t, DESIRED_FORCE_N), "desired", "k--")] + [(r.traces[m].t, r.traces[m].extras["f_ext"][0, :, 0], m, s) for m, s in (("observer", "b-"), ("hogan", "r-"))])])),
        FigureSpec("fig5_2_torques.png", "Figs. 5.2b-d/5.6b-d: joint torques",
                   lambda r: panel_figure("Joint torques", [(f"tau{j + 1} (N m)", [(r.traces[m].t, r.traces[m].tau[0, :, j], m, s) for m, s in (("observer", "b-"), ("hogan", "r-"))]) for j in range(3)])),
        FigureSpec("fig5_3_velocity.png", "Figs. 5.3/5.7: desired against actual tool velocity",
                   lambda r: _velocity_figure(r, model, estimated=False)),
        FigureSpec("fig5_4_observed_velocity.png", "Figs. 5.4/5.8: estimated against actual tool velocity",
                   lambda r: _velocity_figure(r, model, estimated=True)),
    ]
    return result


def _path_figure(result, model, wall):
    fig, ax = plt.subplots(figsize=(4.4, 6.2))  # the path is about three times as tall as it is wide
    ref = result.traces["observer"].q_ref
    ax.plot(ref[:, 0], ref[:, 1], "k--", label="virtual", zorder=zorder("virtual"))
    for m, s in (("observer", "b-"), ("hogan", "r-")):
        pose = model.forward_kinematics(result.traces[m].q[0])
        ax.plot(pose[:, 0], pose[:, 1], s, lw=1, label=m, zorder=zorder(m))
    ax.axvline(wall.position, color="gray", lw=2, label="wall")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.set_title("Tool path, virtual trajectory and wall", fontsize=10)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=4, fontsize=8, frameon=False)  # below, off the path
    fig.tight_layout()
    return fig


def _contact_figure(result, model, wall, trajectory):
    panels = []
    for m in ("observer", "hogan"):
        tr = result.traces[m]
        keep = (tr.t > 3.0) & (tr.t < 7.0)
        x = model.forward_kinematics(tr.q[0])[:, 0]
        panels.append((f"{m}: x (mm)", [
            (tr.t[keep], np.full(keep.sum(), wall.position * 1e3), "wall", "k-"),
            (tr.t[keep], tr.q_ref[keep, 0] * 1e3, "virtual", "k--"),
            (tr.t[keep], x[keep] * 1e3, "actual", "b-."),
        ]))
    return panel_figure("Contact detail", panels)


def _velocity_figure(result, model, *, estimated: bool):
    panels = []
    for m in ("observer", "hogan"):
        tr = result.traces[m]
        xdot = np.einsum("...ij,...j->...i", model.jacobian(tr.q[0]), tr.v[0])
        other = np.einsum("...ij,...j->...i", model.jacobian(tr.q_meas[0]), tr.v_hat[0]) if estimated else tr.v_ref
        label = "estimated" if estimated else "desired"
        for k, axis in enumerate("xy"):
            panels.append((f"{m}: v_{axis} (m/s)", [(tr.t, other[:, k], label, "k--" if not estimated else "r-"), (tr.t, xdot[:, k], "actual", "b-")]))
    return panel_figure("Tool velocity: " + ("estimated" if estimated else "desired") + " vs. actual", panels)


#: This study, declared (:class:`rovo.studies.study.Study`); ``expected_s``: rough run time on one core: in processes the longest start first.
STUDY = Study(NAME, TITLE, run, expected_s=30, tuning=Tunable(GAINS, simulate_method, method_metrics, "force_err_mean_n", np.inf,
                                                                 MODEL, DT, estimator))
