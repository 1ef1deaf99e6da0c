"""Full-order vs. reduced-order observer of the linear servo, thesis 1.1 (Examples 1.1 and 1.2).

The servo of 1.1 (m = 1.166 kg m², b = 4.54 N m s, SPEC 1.1) is driven open
loop by the feed-forward torque u = m q̈_d + b q̇_d of the raised cosine
q_d(t) = 30° (1 − cos πt) (a 0.5 Hz swing from rest, |u| ≤ 13 N m), held over
each 4 ms sample; the torque does not depend on any estimate, so every
observer sees the same motion. Both observers place their error poles at the
same speed, −λ = −20 1/s: the full-order observer (1.3) both poles at −λ
(l = (2λ − b/m, (λ − b/m)²) = (36.1, 259.4)), the reduced-order observer
(1.9) its pole at −λ (l_r = λ − b/m = 16.1 1/s). Both use the exact
(zero-order-hold) discretisation of rovo.observers.linear_servo, so with
exact positions the reduced-order error is x̃(0) e^{−λt} at the samples.

Every observer starts with the velocity error x̃(0) = q̇(0) − x̂(0) =
5 °/s. `full-order` also starts with the position error q(0) − q̂(0) = 1°:
its velocity error is then (x̃(0) + ((λ − b/m) x̃(0) − (λ − b/m)² · 1°) t)
e^{−λt}, which crosses zero at t ≈ 28 ms and overshoots. A full-order
observer started on the measured position (`full-order-no-position-error`)
does not overshoot (for λ > b/m its error (1 + (λ − b/m)t) x̃(0) e^{−λt}
keeps its sign), but, second order, it decays more slowly than the
reduced-order error. The reduced-order observer has no position estimate to
start wrong. `-noisy` repeats the pair with 0.0818° Gaussian position noise
(the seed's): at the same pole speed the reduced-order observer passes more
noise, through its direct gain on the position increment.

Metrics (deg/s, s): `vel_est_overshoot_deg_s`, the largest excursion of
x̃ past zero opposite to x̃(0); `vel_est_settling_time_s`, the time after
which |x̃| stays within 2 % of |x̃(0)|; `vel_est_dev_continuous_deg_s`, the
largest deviation of the sampled error from the continuous observer's error
exp((A − lc)t) x̃(0) (exact for the reduced order; O(Δ) for the full order,
whose sampled error matrix has the continuous poles but cannot be
exp((A − lc)Δ) itself) — these three without noise only, where they mean
something; `vel_est_rms_run_deg_s`, the RMS of x̃ over the whole run, and
`vel_est_rms_deg_s`, after the first second (as in
rovo.sim.metrics.trace_metrics). The thesis prints no numbers for this study.
The other trace metrics (tracking error, torque, chatter) are left out: the
loop is open and the same for every method. The plant is rovo's RK4 (8
sub-steps), not the exact sampled model the observers are built on, so the
noise-free steady error is its integration error (about 1e-8 deg/s).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.linalg import expm

from rovo.sim import metrics
from rovo.observers.reference import Reference
from rovo.models import LinearServo
from rovo.logs.sensor import PositionSensor
from rovo.observers.linear_servo import LinearFullOrderObserver, LinearReducedOrderObserver, full_order_error_matrix, reduced_order_error_matrix
from rovo._util.progress import ProgressCallback, silent
from rovo.sim import simulate
from rovo.studies import figures
from rovo.studies.result import ExperimentResult, FigureSpec
from rovo.studies.study import Study

NAME = "servo"
TITLE = "Linear servo: full-order (1.3) vs. reduced-order (1.9) observer (1.1, Examples 1.1-1.2)"
DT = 0.004  # s
DURATION_S = 2.0
POLE = -20.0  # 1/s, every error pole
VELOCITY_ERROR_DEG_S = 5.0  # x~(0) = qdot(0) - x^(0)
POSITION_ERROR_DEG = 1.0  # q(0) - q^(0), full-order only
AMPLITUDE_DEG = 30.0
FREQUENCY_HZ = 0.5
NOISE_STD_DEG = 0.0818
SETTLING_BAND = 0.02
FIGURE_WINDOW_S = 0.6

deg = np.deg2rad


@dataclass(frozen=True)
class RaisedCosine:
    """q_d(t) = A (1 − cos ωt) on one joint (rad), from rest at q_d = 0."""

    amplitude: float
    omega: float

    def __call__(self, t) -> Reference:
        t = np.asarray(t, dtype=float)[..., None]
        w, a = self.omega, self.amplitude
        return Reference(a * (1.0 - np.cos(w * t)), a * w * np.sin(w * t), a * w * w * np.cos(w * t))


@dataclass(frozen=True)
class FeedForward:
    """Open-loop torque: the model's inverse dynamics of the reference, independent of the estimate."""

    model: object

    def __call__(self, q_n, v_hat, ref: Reference) -> np.ndarray:
        return np.broadcast_to(self.model.inverse_dynamics(ref.q, ref.v, ref.a), np.shape(q_n)).copy()



def continuous_error(E: np.ndarray, e0: np.ndarray, dt: float, n_samples: int) -> np.ndarray:
    r"""Velocity error (last state) of the continuous error dynamics ė = E e from ``e0`` at t = 0, Δ, 2Δ, ...

    :math:`e(k\Delta) = (e^{E\Delta})^k e_0`, exact up to rounding.
    """
    step = expm(np.asarray(E, dtype=float) * dt)
    out = np.empty((n_samples, len(e0)))
    out[0] = e0
    for k in range(1, n_samples):
        out[k] = step @ out[k - 1]
    return out[:, -1]


def _error_metrics(trace, theory_deg: np.ndarray | None) -> dict[str, np.ndarray]:
    """The error metrics of one method; the transient ones only without noise (``theory_deg`` given)."""
    err = np.rad2deg(trace.v - trace.v_hat)  # (B, N, 1), deg/s
    out = {}
    if theory_deg is not None:
        e0 = VELOCITY_ERROR_DEG_S
        out["vel_est_overshoot_deg_s"] = metrics.overshoot(err, e0, 0.0)
        out["vel_est_settling_time_s"] = metrics.settling_time(trace.t, err, e0, 0.0, SETTLING_BAND)
    out["vel_est_rms_run_deg_s"] = metrics.rms(err, trace.t, t_from=0.0)
    out["vel_est_rms_deg_s"] = metrics.rms(err, trace.t)  # after 1 s, as in rovo.sim.metrics.trace_metrics
    if theory_deg is not None:
        out["vel_est_dev_continuous_deg_s"] = np.max(np.abs(err - theory_deg[None, :, None]), axis=-2)
    return out


def run(seeds: Sequence[int] = (0,), *, quick: bool = False, progress: ProgressCallback = silent) -> ExperimentResult:
    """Run the noise-free observers (the seed only labels them) and the noisy pair over ``seeds``.

    ``quick`` changes nothing: the study takes a second.
    """
    model = LinearServo()
    full = LinearFullOrderObserver.from_poles(model, [POLE, POLE])
    reduced = LinearReducedOrderObserver.from_pole(model, POLE)
    setups = {
        "full-order": (replace(full, position_offset=float(deg(POSITION_ERROR_DEG))), 0.0),
        "full-order-no-position-error": (full, 0.0),
        "reduced-order": (reduced, 0.0),
        "full-order-noisy": (replace(full, position_offset=float(deg(POSITION_ERROR_DEG))), NOISE_STD_DEG),
        "reduced-order-noisy": (reduced, NOISE_STD_DEG),
    }
    trajectory = RaisedCosine(deg(AMPLITUDE_DEG), 2 * np.pi * FREQUENCY_HZ)
    traces = {
        name: simulate(
            model, FeedForward(model), estimator, trajectory, dt=DT, duration=DURATION_S, q0=[0.0],
            v_hat0=[-deg(VELOCITY_ERROR_DEG_S)], sensor=PositionSensor(float(deg(std))), seeds=seeds,
        )
        for name, (estimator, std) in setups.items()
    }
    n_samples = len(traces["reduced-order"].t)
    e_full = np.array([POSITION_ERROR_DEG, VELOCITY_ERROR_DEG_S])  # deg, deg/s: linear, so degrees carry through
    theory = {
        "full-order": continuous_error(full_order_error_matrix(model, full.l), e_full, DT, n_samples),
        "full-order-no-position-error": continuous_error(full_order_error_matrix(model, full.l), e_full * [0, 1], DT, n_samples),
        "reduced-order": continuous_error(reduced_order_error_matrix(model, reduced.l_r), e_full[1:], DT, n_samples),
    }
    table = {name: _error_metrics(tr, theory.get(name)) for name, tr in traces.items()}
    result = ExperimentResult(NAME, TITLE, list(seeds), traces, table)
    _findings(result, full, reduced)
    result.notes = __doc__.split("\n\n", 1)[1]
    result.figures = _figures(theory)
    return result


def _findings(result: ExperimentResult, full: LinearFullOrderObserver, reduced: LinearReducedOrderObserver) -> None:
    med = result.median
    over = {m: float(med(m, "vel_est_overshoot_deg_s")[0]) for m in ("full-order", "full-order-no-position-error", "reduced-order")}
    settle = {m: float(med(m, "vel_est_settling_time_s")[0]) for m in over}
    tiny = 1e-6 * VELOCITY_ERROR_DEG_S

    def overshoot_words(m):
        return "no overshoot" if over[m] <= tiny else f"an overshoot of {over[m]:.2f} deg/s ({100 * over[m] / VELOCITY_ERROR_DEG_S:.0f} % of x~(0))"

    result.findings.append(
        f"With every error pole at {POLE:g} 1/s and x~(0) = {VELOCITY_ERROR_DEG_S:g} deg/s, the reduced-order "
        f"observer's error has {overshoot_words('reduced-order')} and settles to 2 % in {settle['reduced-order']:.3f} s; "
        f"the full-order observer's, started {POSITION_ERROR_DEG:g} deg off in position as well, has "
        f"{overshoot_words('full-order')} and settles in {settle['full-order']:.3f} s."
    )
    result.findings.append(
        f"Started on the measured position the full-order error has {overshoot_words('full-order-no-position-error')}, "
        f"but as a second-order response it settles in {settle['full-order-no-position-error']:.3f} s, "
        f"{settle['full-order-no-position-error'] / settle['reduced-order']:.1f}x the reduced-order time."
    )
    dev_r = float(med("reduced-order", "vel_est_dev_continuous_deg_s")[0])
    dev_f = float(med("full-order", "vel_est_dev_continuous_deg_s")[0])
    result.findings.append(
        f"The sampled reduced-order error follows x~(0) e^({POLE:g} t) to {dev_r:.1e} deg/s (first order, exact at "
        f"the samples); the sampled full-order error differs from its continuous counterpart by up to {dev_f:.2f} deg/s "
        f"at Δ = {DT * 1e3:g} ms (same poles, e^(pΔ) = {full.discrete_poles(DT)[0]:.4f}, different error matrix)."
    )
    rms_f = float(med("full-order-noisy", "vel_est_rms_deg_s")[0])
    rms_r = float(med("reduced-order-noisy", "vel_est_rms_deg_s")[0])
    more = "more" if rms_r > rms_f else "less"
    result.findings.append(
        f"With {NOISE_STD_DEG} deg position noise, after 1 s the estimate's RMS error is {rms_r:.2f} deg/s for the "
        f"reduced-order observer against {rms_f:.2f} deg/s for the full-order one: at the same pole speed the "
        f"reduced-order observer passes {more} noise: its estimate holds l_r q directly, and l_r σ = "
        f"{reduced.l_r * NOISE_STD_DEG:.2f} deg/s (l_r = {reduced.l_r:.1f} 1/s)."
    )


def _figures(theory: dict[str, np.ndarray]) -> list[FigureSpec]:
    def transient(r):
        tr = r.traces
        t = tr["reduced-order"].t
        keep = t <= FIGURE_WINDOW_S + 1e-12
        err = {m: np.rad2deg(tr[m].v[0, :, 0] - tr[m].v_hat[0, :, 0])[keep] for m in theory}
        styles = {"full-order": "b-", "full-order-no-position-error": "g-", "reduced-order": "r-"}
        curves = [(t[keep], err[m], m, styles[m]) for m in theory]
        curves += [(t[keep], theory[m][keep], "continuous" if m == "reduced-order" else "", "k:") for m in theory]
        v = np.rad2deg(tr["reduced-order"].v[0, :, 0])[keep]
        vel = [(t[keep], v, "actual", "k-")] + [
            (t[keep], np.rad2deg(tr[m].v_hat[0, :, 0])[keep], m, styles[m]) for m in ("full-order", "reduced-order")
        ]
        return figures.panel_figure(
            f"Servo observers, error poles at {POLE:g} 1/s, no noise",
            [("error q' - x^ (deg/s)", curves), ("velocity (deg/s)", vel)],
        )

    def noisy(r):
        tr = r.traces
        return figures.panel_figure(
            f"Velocity-estimate error q' - x^ with {NOISE_STD_DEG} deg position noise",
            [(f"{label} (deg/s)", [(tr[m].t, np.rad2deg(tr[m].v[0, :, 0] - tr[m].v_hat[0, :, 0]), "", style)])
             for m, label, style in (("full-order-noisy", "full order", "b-"), ("reduced-order-noisy", "reduced order", "r-"))],
        )

    return [
        FigureSpec("servo_error_transient.png",
                   "Examples 1.1 and 1.2: velocity-estimate error of the full-order and reduced-order observers "
                   "(dotted: the continuous observers' errors) and the velocity against its estimates", transient),
        FigureSpec("servo_noise.png", "The two observers' velocity-estimate errors under position noise", noisy),
    ]


#: This study, declared (:class:`rovo.studies.study.Study`).
STUDY = Study(NAME, TITLE, run)
