r"""Empirical region of attraction of the sampled observer loops of Theorems 1–5.

The theorems give *sufficient* balls of initial errors; this module measures
how far the simulated loop really converges from, to show how conservative
each ball is.

Set-up (noise-free sensor, the functional :class:`~rovo.observers.ReducedOrderObserver`
with ``discretisation="zoh"``, :func:`rovo.simulate` with its RK4 plant):

* **Theorem 1** — the observer alone, :math:`e = \tilde x \in \mathbb R^n`.
  The arm follows :math:`q_d(t) = q_c + (v_{max}/\omega)\sin(\omega t)\,u`,
  :math:`\|u\| = 1`, so :math:`\|\dot q_d\| \le v_{max}`
  (the :math:`m_v` of the theorem) with the peak speed at :math:`t = 0`,
  driven by a torque that never uses the estimate,
  :math:`\tau = H(q)[\ddot q_d - \omega_n^2(q - q_d)] + C(q, \dot q_d)\dot q_d
  + F\dot q_d + g(q)` (:class:`TrajectoryDriver`), started on the
  trajectory. The observer starts at :math:`\hat x(0) = \dot q(0) - \tilde x(0)`.
* **Theorem 2** — observer + PD + gravity (:class:`~rovo.control.PDGravity`)
  to the set point :math:`q_d = q_c`; :math:`e = (\tilde x, \dot{\tilde q},
  \tilde q) \in \mathbb R^{3n}` as in the theorem.
* **Theorem 3** — observer + the tracking law (3.8)
  (:class:`~rovo.control.ModelBasedTracking`) on the sinusoid above
  (:math:`\|\dot q_d\| \le v_{max} = m_d`); :math:`e = (\tilde x, \dot{\tilde q},
  \tilde q)` relative to :math:`(q_d(0), \dot q_d(0))`.
* **Theorem 4** — the adaptive observer alone
  (:class:`~rovo.observers.AdaptiveObserver` without a reference, law
  (4.3)) on Theorem 1's driven sinusoid; :math:`e = (\tilde x, \tilde a) \in
  \mathbb R^{n+p}` with :math:`\tilde a = \hat a - a` over the model's ``unknown``
  parameters, so :math:`\hat a(0) = a + \tilde a(0)`.
* **Theorem 5** — the adaptive observer-controller: the same estimator with
  the sinusoid as its reference (law (4.12)) and the adaptive tracking law
  (4.11) (:class:`~rovo.control.AdaptiveTracking`, :math:`\Lambda = I`);
  :math:`e = (s, \tilde x, \tilde q, \tilde a)`, :math:`s = \dot{\tilde q} + \tilde q`,
  so :math:`\dot q(0) = \dot q_d(0) + s(0) - \tilde q(0)`.

For Theorems 4–5 the estimator uses ``discretisation="zoh"`` (as Theorems 1–3)
and ``law="euler"``: the loop is noise-free, so the bias that
``"decorrelated"`` removes does not arise, and ``"euler"`` is the direct
one-step discretisation of the continuous laws the theorems analyse, without
the decorrelated law's one-sample lag of the regressor (an extra perturbation
the theorems do not have). By default no box projection is used (the theorems
have none); the estimator's guard against a non-positive-definite :math:`\hat H`
stays on. ``projection=(lo, hi)`` adds Remark 2's box (acting from the first
update; :math:`\hat a(0)` itself is not clipped). This matters for Theorem 5:
without a box, :math:`\hat a` can wander, within the Lyapunov level set the
proof allows, to where :math:`\hat H` is nearly singular, and the loop then
diverges through :math:`\hat H^{-1}` — on ``puma560-2dof-payload`` with
K = 200, K_p = 100, K_d = 20, m_d = 0.5 one direction fails from
:math:`\|e(0)\| \approx 2` while the analytic radius is 4.9 (â9 falls to about
−3.9 kg; the same for dt down to 0.25 ms, so it is not a sampling effect),
and with the box [0, 5] kg of 4.4 it converges. The proof takes the
regressor (through :math:`\hat\psi`) as bounded, which needs
:math:`\hat H` uniformly positive definite: the printed ball is only valid
with such a projection.
Γ is ``gamma`` (default 5, as in 4.4). The theorems conclude :math:`\tilde x \to 0`
(Theorem 5: :math:`s, \tilde x, \tilde q \to 0`) with :math:`\tilde a` only bounded
(there is no persistent excitation), so convergence is judged on those
components of :math:`e` alone, while a non-finite or runaway :math:`\hat a` counts as
divergence.

By default :math:`q_c` and :math:`u` are where the Coriolis bound is attained,
:math:`\|C(q_c, u)\| = m_c` (:func:`~rovo.analysis.bounds.coriolis_extremum`):
the quadratic terms the theorems bound are largest there, and the loop's
region is smallest. (Around :math:`q_2 = 0` the PUMA's :math:`C` nearly vanishes
and every loop converges from very large errors.)

**Convergence.** A run from :math:`e(0)` with :math:`\|e(0)\| = r` converges if
its state never becomes non-finite (nor faster than :math:`10^3(1 + r) +
10v_{max}` rad/s, taken as divergence) and, over the last ``window`` (5 %) of the
horizon, :math:`\|e(t)\| \le \text{tol}\cdot r + 2\varepsilon_0 + 10^{-12}`, where
``tol`` = 1 % and :math:`\varepsilon_0` is the largest :math:`\|e(t)\|` in the same
window of the run from :math:`e(0) = 0` (the residual of sampling along a moving
trajectory; zero for a set point). :math:`e` mixes rad/s and rad, as in the
thesis's theorems.

**Search.** Directions :math:`d_j` are uniform on the unit sphere
(seeded). Per direction, the radius is bracketed on a geometric grid
:math:`r_{min}, 2r_{min}, \dots, r_{max}` and the bracket is then narrowed in
``rounds`` rounds of ``points`` equally spaced trial norms — bisection with
``points`` trial points per round, so each round is one batched simulation of
every direction and trial norm at once. A direction's radius is the largest
tested norm below its first failure (so every tested norm up to it converged);
the relative resolution is :math:`1/(\text{points}+1)^{\text{rounds}}` of a
factor-2 bracket. The empirical radius is the minimum over the directions. It
is an estimate from above of the true region's inner radius (finitely many
directions, one trajectory, a finite horizon), of the *sampled* loop at period
``dt``, which approaches the continuous loop of the theorems as ``dt → 0``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from rovo._util.checks import finite_array, positive_gain, positive_scalar
from rovo.control import AdaptiveTracking, ModelBasedTracking, PDGravity
from rovo.control.base import Controller
from rovo.observers.reference import Reference
from rovo.models.base import ArmModel, matvec
from rovo.observers import AdaptiveObserver, ReducedOrderObserver
from rovo.observers.quarantine import Quarantined
from rovo.sim import RK4Plant, simulate
from rovo.sim.trajectories import Step
from rovo.analysis.bounds import DEFAULT_MIN_DET_RATIO, coriolis_extremum, workspace_samples
from rovo.analysis.stability import ADAPTIVE_THEOREMS, JOINT_SPACE_THEOREMS
from rovo.analysis.stability_study import StabilityResult, check_inputs, evaluate
from rovo.models import load

EMPIRICAL_THEOREMS = JOINT_SPACE_THEOREMS
DEFAULT_GAMMA = 5.0
"""Adaptation gain Γ = γI of the adaptive loops (the γ of 4.4; the same as ``stability.DEFAULT_GAMMA``)."""


@dataclass(frozen=True)
class Sinusoid:
    r""":math:`q_d(t) = q_c + (v/\omega)\sin(\omega t)\,u` with unit ``direction`` :math:`u`; :math:`\|\dot q_d\| \le v`."""

    center: np.ndarray
    direction: np.ndarray
    speed: float
    omega: float = np.pi

    def __call__(self, t) -> Reference:
        s = np.asarray(t, dtype=float)[..., None]
        u = self.direction
        return Reference(
            self.center + (self.speed / self.omega) * np.sin(self.omega * s) * u,
            self.speed * np.cos(self.omega * s) * u,
            -self.speed * self.omega * np.sin(self.omega * s) * u,
        )


@dataclass(frozen=True)
class TrajectoryDriver(Controller):
    r"""Torque that makes the arm follow ``ref`` without using the velocity estimate (Theorem 1's set-up).

    :math:`\tau = H(q)[\ddot q_d - \omega_n^2(q - q_d)] + C(q, \dot q_d)\dot q_d + F\dot q_d + g(q)`.
    """

    model: ArmModel
    omega_n: float = 20.0  # rad/s

    def __call__(self, q_n, v_hat, ref: Reference) -> np.ndarray:
        m = self.model
        v_d = np.broadcast_to(ref.v, np.shape(q_n))
        accel = ref.a - self.omega_n**2 * (q_n - ref.q)
        return matvec(m.H(q_n), accel) + matvec(m.C(q_n, v_d), v_d) + v_d @ m.F.T + m.g(q_n)


class _Guard:
    """Marks runs of a batch that diverged and keeps them finite, so the others go on (see module docstring)."""

    def __init__(self, cap: np.ndarray):
        self.cap = cap
        self.bad = np.zeros(cap.shape, dtype=bool)

    def mark(self, x: np.ndarray, capped: bool = True) -> np.ndarray:
        bad = ~np.all(np.isfinite(x), axis=-1)
        if capped:
            bad |= np.max(np.abs(np.nan_to_num(x, nan=np.inf)), axis=-1) > self.cap
        self.bad |= bad
        return self.bad


@dataclass
class _GuardedPlant:
    plant: RK4Plant
    guard: _Guard

    def advance(self, q, v, tau, dt):
        q_new, v_new = self.plant.advance(q, v, tau, dt)
        bad = self.guard.mark(q_new, capped=False) | self.guard.mark(v_new)
        return np.where(bad[:, None], q, q_new), np.where(bad[:, None], 0.0, v_new)


@dataclass
class _GuardedController(Controller):
    controller: Controller
    guard: _Guard

    @property
    def takes_estimate(self) -> bool:
        return self.controller.takes_estimate

    def __call__(self, q_n, estimate, ref):
        tau = self.controller(q_n, estimate, ref)
        bad = self.guard.mark(tau, capped=False)
        return np.where(bad[:, None], 0.0, tau)


@dataclass(frozen=True)
class EmpiricalRegion:
    """The measured region of attraction (module docstring).

    Attributes
    ----------
    radius : float
        Minimum over directions of the largest converging ``‖e(0)‖``.
    per_direction : tuple of float
        That norm for each direction.
    capped : bool
        True if the minimum direction still converged at ``r_max`` (the region is at least that big).
    below_min : bool
        True if some direction failed already at ``r_min`` (the radius is then reported as 0).
    max_speed : float
        Largest ``‖q̇(t)‖`` of the run from ``e(0) = 0`` (rad/s); for Theorems 1, 4 it should not exceed ``vmax``.
    """

    theorem: int
    radius: float
    per_direction: tuple[float, ...]
    capped: bool
    below_min: bool
    max_speed: float
    directions: int
    seed: int
    dt: float
    horizon: float
    tol: float
    r_min: float
    r_max: float

    def to_json(self) -> dict:
        return {
            "radius": self.radius,
            "per_direction": list(self.per_direction),
            "capped": self.capped,
            "below_min": self.below_min,
            "max_speed": self.max_speed,
            "directions": self.directions,
            "seed": self.seed,
            "dt": self.dt,
            "horizon": self.horizon,
            "tol": self.tol,
            "r_min": self.r_min,
            "r_max": self.r_max,
        }


@dataclass(frozen=True)
class _Setup:
    """One theorem's loop: what to simulate from a batch of initial errors, and the error it measures."""

    theorem: int
    dim: int
    trajectory: object
    controller: object
    n: int = 0
    a_true: np.ndarray | None = None  # the unknown parameters' true values (Theorems 4-5)

    def initial(self, e0: np.ndarray):
        """``(q0, v0, v_hat0, a_hat0)`` for the batch ``e0``; ``a_hat0`` is None for Theorems 1-3."""
        n = self.n
        ref = self.trajectory(np.zeros(1))
        q_d, v_d = ref.q[0], ref.v[0]
        rows = (e0.shape[0], n)
        if self.theorem in (1, 4):
            q0 = np.broadcast_to(q_d, rows).copy()
            v0 = np.broadcast_to(v_d, rows).copy()
            a0 = None if self.theorem == 1 else self.a_true + e0[:, n:]
            return q0, v0, v0 - e0[:, :n], a0
        if self.theorem == 5:
            es, ex, eq = e0[:, :n], e0[:, n : 2 * n], e0[:, 2 * n : 3 * n]
            v0 = v_d + es - eq  # s = qdot~ + q~
            return q_d + eq, v0, v0 - ex, self.a_true + e0[:, 3 * n :]
        ex, ev, eq = e0[:, :n], e0[:, n : 2 * n], e0[:, 2 * n :]
        v0 = v_d + ev
        return q_d + eq, v0, v0 - ex, None

    def error(self, trace) -> np.ndarray:
        """Norm of the part of e that the theorem sends to zero (all of it, but ã for Theorems 4-5)."""
        x_tilde = trace.v - trace.v_hat
        if self.theorem in (1, 4):
            e = x_tilde
        elif self.theorem == 5:
            q_err = trace.q - trace.q_ref
            e = np.concatenate((trace.v - trace.v_ref + q_err, x_tilde, q_err), axis=-1)
        else:
            e = np.concatenate((x_tilde, trace.v - trace.v_ref, trace.q - trace.q_ref), axis=-1)
        return np.linalg.norm(e, axis=-1)


def _setup(model, theorem, K, Kp, Kd, vmax, q_center, direction, omega) -> _Setup:
    n = model.n_dof
    if theorem in ADAPTIVE_THEOREMS and not (model.has_regressor and model.unknown):
        raise ValueError(f"theorem {theorem} adapts unknown parameters, and model {model.name!r} has none "
                         "(use e.g. puma560-2dof-payload)")
    if q_center is None or direction is None:
        _, q_star, x_star = coriolis_extremum(model, workspace_samples(n))
    center = q_star if q_center is None else finite_array(q_center, "q_center", shape=(n,))
    if direction is None:
        direction = x_star
    direction = finite_array(direction, "direction", shape=(n,))
    if not np.linalg.norm(direction) > 0:
        raise ValueError("direction must be non-zero")
    direction = direction / np.linalg.norm(direction)
    if theorem in (1, 3, 4, 5):
        if vmax is None:
            raise ValueError(f"theorem {theorem} needs vmax (rad/s), the speed bound of its trajectory")
        trajectory = Sinusoid(center, direction, float(vmax), positive_scalar(omega, "omega"))
    else:
        trajectory = Step(center)
    if theorem in (1, 4):
        controller = TrajectoryDriver(model)
    else:
        if Kp is None or Kd is None:
            raise ValueError(f"theorem {theorem} needs Kp and Kd")
        law = {2: PDGravity, 3: ModelBasedTracking, 5: AdaptiveTracking}[theorem]
        controller = law(model, positive_gain(Kp, "Kp", n), positive_gain(Kd, "Kd", n))
    if theorem in ADAPTIVE_THEOREMS:
        theta = np.asarray(model.parameterisation.theta, dtype=float)
        a_true = theta[model.parameterisation.unknown_index]
        p = a_true.size
        return _Setup(theorem, (n if theorem == 4 else 3 * n) + p, trajectory, controller, n, a_true)
    return _Setup(theorem, n if theorem == 1 else 3 * n, trajectory, controller, n)


def _converges(model, setup, make_observer, e0, radii, *, dt, horizon, tol, window, vmax):
    """Simulate the batch ``e0`` ``(B, m)`` plus a zero-error run; convergence of each row, and the zero run's peak speed.

    ``make_observer(a_hat0)`` builds the estimator (``a_hat0`` is None but for Theorems 4-5).
    """
    e_all = np.concatenate((e0, np.zeros((1, setup.dim))))
    r_all = np.concatenate((radii, [0.0]))
    guard = _Guard(1e3 * (1.0 + r_all) + 10.0 * (vmax or 0.0))
    q0, v0, vh0, a0 = setup.initial(e_all)
    observer = make_observer(a0)
    with np.errstate(all="ignore"):
        trace = simulate(
            model, _GuardedController(setup.controller, guard), Quarantined(observer, guard), setup.trajectory,
            dt=dt, duration=horizon, q0=q0, v0=v0, v_hat0=vh0, seeds=range(len(r_all)),
            plant=_GuardedPlant(RK4Plant(model), guard),
        )
        err = setup.error(trace)
    w = max(1, int(round(window * err.shape[1])))
    tail = err[:, -w:].max(axis=1)
    floor = tail[-1] if np.isfinite(tail[-1]) else np.inf
    ok = ~guard.bad & np.all(np.isfinite(err), axis=1) & (tail <= tol * r_all + 2.0 * floor + 1e-12)
    speed = float(np.max(np.linalg.norm(trace.v[-1], axis=-1)))
    return ok[:-1], speed


def empirical_region(
    model: ArmModel,
    theorem: int,
    K,
    Kp=None,
    Kd=None,
    *,
    vmax: float | None = None,
    directions: int = 16,
    seed: int = 0,
    dt: float = 1e-3,
    horizon: float = 5.0,
    tol: float = 0.01,
    window: float = 0.05,
    r_min: float = 1e-3,
    r_max: float = 1e3,
    rounds: int = 2,
    points: int = 8,
    q_center=None,
    direction=None,
    omega: float = np.pi,
    gamma=None,
    projection=None,
) -> EmpiricalRegion:
    """Measure the region of attraction of Theorem ``theorem``'s loop (module docstring).

    For Theorems 4–5 the radius covers ‖(x̃, ã)(0)‖ resp. ‖(s, x̃, q̃, ã)(0)‖ (ã in the units of the unknown
    parameters, e.g. kg), convergence being judged without ã.

    Parameters
    ----------
    model : ArmModel
        Plant and observer model (exact, so only the initial error matters).
    theorem : {1, 2, 3, 4, 5}
        Which loop (4, 5 need a model with ``unknown`` parameters, e.g. ``puma560-2dof-payload``).
    K, Kp, Kd : array_like, shape (n,) or scalar
        Observer gain (1/s), and for Theorems 2, 3, 5 the controller gains (N·m/rad, N·m·s/rad).
    vmax : float
        Speed bound of the trajectory (rad/s) for Theorems 1, 3, 4, 5.
    directions, seed : int
        Number of random directions of ``e(0)`` and their seed.
    dt, horizon : float
        Sampling period and length of each run (s).
    tol, window : float
        Convergence: ``‖e‖ ≤ tol·‖e(0)‖`` (+ sampling residual) over the last ``window`` fraction.
    r_min, r_max : float
        Range of ``‖e(0)‖`` searched.
    rounds, points : int
        Refinement rounds and trial norms per round.
    q_center : array_like, optional
        Set point (Theorem 2) or centre of the sinusoid (Theorems 1, 3), rad;
        default the configuration where the Coriolis bound :math:`m_c` is
        attained (:func:`~rovo.analysis.bounds.coriolis_extremum`), the worst
        place for the quadratic terms the theorems bound.
    direction : array_like, optional
        Direction :math:`u` of the sinusoid's velocity; default the unit
        :math:`x` attaining :math:`m_c` there.
    omega : float
        Frequency of the sinusoid (rad/s).
    gamma : float or array_like, optional
        Adaptation gain Γ of Theorems 4–5 (default ``DEFAULT_GAMMA``).
    projection : (lo, hi), optional
        Box for â of Theorems 4–5 (Remark 2; module docstring); default none.
    """
    dt, horizon, r_min, r_max = _check_search(theorem, directions, rounds, points, dt, horizon, r_min, r_max, vmax)
    setup = _setup(model, theorem, K, Kp, Kd, vmax, q_center, direction, omega)
    make_observer = _observer_factory(model, setup, positive_gain(K, "K", model.n_dof), gamma, projection)
    dirs = np.random.default_rng(seed).standard_normal((int(directions), setup.dim))
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    options = dict(dt=dt, horizon=horizon, tol=tol, window=window, vmax=vmax)

    def run(idx, trial):  # trial: (len(idx), P) norms along the directions idx -> (len(idx), P) converged
        e0 = (dirs[idx, None, :] * trial[:, :, None]).reshape(-1, setup.dim)
        ok, speed = _converges(model, setup, make_observer, e0, trial.reshape(-1), **options)
        return ok.reshape(trial.shape), speed

    grid = np.geomspace(r_min, r_max, int(np.ceil(np.log2(r_max / r_min))) + 1)
    lo, hi, first, max_speed = _bracket(run, len(dirs), grid)
    _narrow(run, lo, hi, (first > 0) & (first < len(grid)), int(rounds), int(points))
    return EmpiricalRegion(
        theorem=int(theorem), radius=float(lo.min()), per_direction=tuple(float(x) for x in lo),
        capped=bool(first[np.argmin(lo)] == len(grid)), below_min=bool(np.any(first == 0)),
        max_speed=max_speed, directions=int(directions), seed=int(seed), dt=dt, horizon=horizon, tol=float(tol),
        r_min=r_min, r_max=r_max,
    )


def _check_search(theorem, directions, rounds, points, dt, horizon, r_min, r_max, vmax):
    """The search's options checked: ``(dt, horizon, r_min, r_max)`` as floats."""
    if theorem not in EMPIRICAL_THEOREMS:
        raise ValueError(f"the empirical region is implemented for theorems {EMPIRICAL_THEOREMS}, got {theorem!r}")
    for name, value in (("directions", directions), ("rounds", rounds), ("points", points)):
        if int(value) != value or value < 1:
            raise ValueError(f"{name} must be a positive integer, got {value!r}")
    dt, horizon = positive_scalar(dt, "dt"), positive_scalar(horizon, "horizon")
    r_min, r_max = positive_scalar(r_min, "r_min"), positive_scalar(r_max, "r_max")
    if r_max <= r_min:
        raise ValueError(f"r_max must exceed r_min, got {r_min} and {r_max}")
    if vmax is not None and not (np.isfinite(vmax) and vmax >= 0):
        raise ValueError(f"vmax must be finite and >= 0, got {vmax!r}")
    return dt, horizon, r_min, r_max


def _observer_factory(model, setup: _Setup, K, gamma, projection):
    """``make_observer(a_hat0)``: the theorem's estimator, adaptive (Theorems 4-5) from ``a_hat0`` or the fixed observer."""
    if setup.theorem in ADAPTIVE_THEOREMS:
        gamma = DEFAULT_GAMMA if gamma is None else gamma
        reference = setup.trajectory if setup.theorem == 5 else None
        return lambda a0: AdaptiveObserver(model, K, gamma, a0, "zoh", "euler", projection, reference)
    fixed = ReducedOrderObserver(model, K, "zoh")
    return lambda a0: fixed


def _bracket(run, D: int, grid: np.ndarray):
    """Every direction on the geometric ``grid``: ``(lo, hi, first, max_speed)``.

    ``first`` is the index of the first failing norm per direction (``len(grid)``
    if none fails), ``lo``/``hi`` the bracket around it (0 below the grid, inf above).
    """
    ok, max_speed = run(np.arange(D), np.broadcast_to(grid, (D, len(grid))).copy())
    first = np.where(ok.all(axis=1), len(grid), np.argmin(ok, axis=1))
    lo = np.where(first == 0, 0.0, grid[np.maximum(first - 1, 0)])
    hi = np.where(first == len(grid), np.inf, grid[np.minimum(first, len(grid) - 1)])
    return lo, hi, first, max_speed


def _narrow(run, lo: np.ndarray, hi: np.ndarray, open_: np.ndarray, rounds: int, points: int) -> None:
    """Narrow the brackets ``[lo, hi)`` of the ``open_`` directions in place: ``rounds`` rounds of ``points`` trials."""
    for _ in range(rounds):
        idx = np.flatnonzero(open_)
        if idx.size == 0:
            break
        frac = np.arange(1, points + 1) / (points + 1)
        trial = lo[idx, None] + (hi[idx] - lo[idx])[:, None] * frac
        ok, _ = run(idx, trial)
        f = np.where(ok.all(axis=1), points, np.argmin(ok, axis=1))
        new_lo = np.where(f == 0, lo[idx], trial[np.arange(idx.size), np.maximum(f - 1, 0)])
        new_hi = np.where(f == points, hi[idx], trial[np.arange(idx.size), np.minimum(f, points - 1)])
        lo[idx], hi[idx] = new_lo, new_hi


def with_empirical(result: StabilityResult, arm: ArmModel, **options) -> StabilityResult:
    """``result`` with the region of attraction of its loop on ``arm`` measured by simulation.

    ``options`` are those of :func:`~rovo.studies.region.empirical_region`
    (``directions``, ``seed``, ``dt``, ``horizon``, ``r_max``, ``projection``, ...).
    """
    extra = {"gamma": result.gamma} if result.theorem in ADAPTIVE_THEOREMS else {}
    region = empirical_region(arm, result.theorem, result.K, result.Kp, result.Kd, vmax=result.vmax, **extra, **options)
    return replace(result, empirical=region)


def analyse(
    model: ArmModel | str,
    theorem: int,
    K,
    Kp=None,
    Kd=None,
    *,
    q=None,
    constants: str = "derived",
    empirical: bool = False,
    empirical_options: dict | None = None,
    min_det_ratio: float = DEFAULT_MIN_DET_RATIO,
    **inputs,
) -> StabilityResult:
    """Evaluate Theorem ``theorem`` for ``model`` and gains; optionally measure the region by simulation.

    The theorem's inputs (``theorem``, ``K``, ``Kp``, ``Kd`` and the keywords
    ``vmax``, ``gamma``, ``beta``, ``unequal_kd`` of ``inputs``) are those of
    :func:`~rovo.analysis.stability_study.check_inputs`, which checks them.

    Parameters
    ----------
    model : ArmModel or str
        The arm, or its registry name.
    theorem : {1, 2, 3, 4, 5, 6}
        Theorem 6 needs a model with kinematics (``has_kinematics``); its bounds are Cartesian
        (:func:`~rovo.analysis.bounds.cartesian_bounds`), ``Kp``, ``Kd`` are :math:`G`, :math:`B` of (5.6)
        and ``vmax`` is :math:`m_d \\ge \\|\\dot x_v\\|`; it has no β.
    K : array_like
        Observer gain, diagonal (scalar or ``n`` values, 1/s).
    Kp, Kd : array_like, optional
        Controller gains (diagonal; N·m/rad, N·m·s/rad) for Theorems 2, 3, 5; for Theorem 6 the
        Cartesian :math:`G` and :math:`B` of (5.6).
    vmax : float, optional
        Velocity bound (rad/s): :math:`m_v \\ge \\|\\dot q\\|` for Theorems 1, 4,
        :math:`m_d \\ge \\|\\dot q_d\\|` for Theorems 3, 5; for Theorem 6 the Cartesian
        :math:`m_d \\ge \\|\\dot x_v\\|` (m/s and rad/s).
    gamma : array_like, optional
        Adaptation gain Γ (diagonal) for Theorems 4, 5; default ``DEFAULT_GAMMA``.
    beta : float
        The theorems' β > 0 (``DEFAULT_BETA``).
    q : array_like, shape (M, n), optional
        Workspace samples (default :func:`~rovo.analysis.bounds.workspace_samples`).
    unequal_kd : {"diagonal", "error"}
        How to treat a ``Kd`` that is not :math:`k_dI` (:mod:`rovo.analysis.stability` docstring).
    constants : {"derived", "printed"}
        Theorem 5's a, b, c.
    min_det_ratio : float
        Theorem 6's singularity margin (:func:`~rovo.analysis.bounds.nonsingular_samples`).
    empirical : bool
        Also measure the region by simulation (Theorems 1–5, :func:`with_empirical` with ``empirical_options``).
    """
    arm = load(model) if isinstance(model, str) else model
    checked = check_inputs(arm, theorem, K, Kp, Kd, empirical=empirical, **inputs)
    result = evaluate(arm, checked, q=q, constants=constants, min_det_ratio=min_det_ratio)
    return with_empirical(result, arm, **(empirical_options or {})) if empirical else result


__all__ = ["DEFAULT_GAMMA", "EMPIRICAL_THEOREMS", "EmpiricalRegion", "Sinusoid", "TrajectoryDriver", "analyse",
           "empirical_region", "with_empirical"]
