r"""Choosing, per joint, the velocity estimator and its parameters from a log alone (no velocity truth).

:func:`select_estimator` tunes every registered estimator on the log and
ranks them, joint by joint, against a **pseudo-truth built from the log
itself**, then returns a :class:`Selection`: the choice per joint, every
method's score, and a ready streaming estimator for the control loop.

**The reference: a forward-looking local polynomial.** At each row *i* the
reference velocity is the slope at :math:`t_i` of a least-squares polynomial
of degree *p* fitted to the positions of the rows strictly *after* it, within
a horizon *H* (:math:`t_i < t_k \le t_i + H`), on the logged timestamps
(jitter and dropped samples need nothing special) and without the repeated
(stale) rows. It is non-causal: it has no lag, and it averages far more
samples than a causal estimator may (its horizon is not paid for in delay).

Why only *future* samples, and not a centred (zero-phase) window? A causal
estimate at row *i* depends on the noise of the rows up to *i*; a reference
made from rows after *i* depends on none of them. The two errors are then
independent, so the mean square of the difference splits exactly:

.. math::

    \mathrm{E}\,(\hat v - v_{ref})^2 = \mathrm{E}\,(\hat v - v)^2
      + \underbrace{\sigma^2 \textstyle\sum_k w_k^2}_{\text{reference noise}}
      + b^2,

with :math:`w_k` the reference's weights on the positions (known: the fit is
linear) and :math:`\sigma` the position noise measured on the log
(:func:`rovo.logs.encoder.position_noise`, quantisation included as
:math:`s^2/12`). A centred window shares the noise of the past half with the
estimate; that cross term rewards the estimators whose noise looks like the
reference's and cannot be removed for a nonlinear estimator. The price of a
one-sided fit is a larger variance than a centred one — but the variance is a
known constant, the same for every estimator, so it changes no ranking and is
subtracted from the reported error.

**The torque-driven motion.** A polynomial in time cannot follow the part
of the motion that the applied torque drives from sample to sample — in a
closed loop the controller feeds the measurement noise back into the torque,
and the arm's velocity carries it. Given the model, the linear system
:math:`H(q)\dot u + F u = \tau` is integrated along the log (its position
:math:`x`, its rate :math:`u`, both known exactly), the same fit is applied to
:math:`x`, and its error there, :math:`\mathrm{fit}(x) - u`, is subtracted
from the fit of the positions. Gravity, Coriolis terms and the drift of
:math:`u` are smooth and stay with the polynomial. On the simulated PUMA
2-DOF this halves the reference's error (36 → 19 and 45 → 23 mrad/s on an
8 s log at 250 Hz); on the UR5 with its stiff wrist (damping 20 N·m·s/rad on
a small inertia) the viscous term is what makes it work.

**The horizon and the bias.** A degree-*p* slope has a bias
:math:`b \propto q^{(p+1)} H^p`: too long a horizon on a fast motion would
make every estimator look bad in proportion to how little it resembles the
reference's bias (the trap of imitating the smoother). The bias is measured
rather than assumed: for consecutive horizons :math:`H_k < H_{k+1} = rH_k`
the two references share their noise, so the variance of their difference is
known exactly (:math:`\sigma^2\sum_k (w_k - w'_k)^2`), and what the mean
square of their difference has beyond it is the growth of the bias,
:math:`b_{k+1}(1 - r^{-p})`. Per joint the horizon (and degree) with the
smallest estimated noise plus squared bias is used, so a fast motion gets a
short horizon by itself.

**Scores.** Each method is searched against the reference
(:mod:`rovo.tuning.grid_search`): a model-free method per joint, on a log
grid of its parameter, every joint and many values in one pass over the
log; a model-based method on a grid of one value for every joint, screened
on a prefix of the log. The score of a parameter set on a joint is the mean
square of :math:`\hat v - v_{ref}` over the rows after a 1 s warm-up and
before the last horizon, and a joint takes the set best for it. With :math:`D` the RMS of
:math:`\hat v - v_{ref}` and :math:`r` the reference's own estimated RMS
error (:math:`r^2 = \sigma^2\overline{\sum w^2} + b^2`), the estimated RMS
error of a method on a joint is :math:`\sqrt{D^2 - r^2}` (the two errors are
independent). The position-noise parameters of the Kalman filters and EKFs
are held at the log's σ and encoder step; the rest are searched.

**What is reported, and how sure it is.** :math:`r` is itself an estimate:
on the benchmark's logs (two arms, five conditions, 250 Hz and 1 kHz) the
reference's true RMS error was 0.85–1.62 times it — higher where the bias
estimate is rough, the quantisation not white (a 12-bit encoder) or the
torque-driven correction imperfect (a wrong model). The reference's error is
taken to lie within :data:`REFERENCE_ERROR_RANGE` times :math:`r`. By the
triangle inequality, which holds whatever the correlation of the two
errors, the estimator's RMS error is then **at most** :math:`D + r_{hi}`:
the bound that is printed, and that ``tests/tuning/test_truth_free.py`` checks
against the truth. An estimate below the uncertainty of :math:`r^2`,
:math:`\sqrt{r_{hi}^2 - r_{lo}^2}` (the reference's **resolution**), cannot
be told from zero: it is reported as below the resolution, never as 0. On
a log almost free of noise the estimate of :math:`r` sees only the fit's
extrapolated bias, while approximations it leaves out (the first-order
integration of the torque-driven motion) remain; :math:`r` is therefore
taken as at least :data:`RESOLUTION_FLOOR` of the reference's RMS velocity.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from rovo.logs.log import Log
from rovo.observers import REGISTRY, get
from rovo.tuning.estimators import WARMUP_S

__all__ = ["DEFAULT_EXCLUDED", "REFERENCE_ERROR_RANGE", "JointChoice", "Reference", "Selection", "forward_reference",
           "select_estimator"]

#: Methods left out of ``auto`` by default: the adaptive observer learns the
#: model's parameters (a scalar or per-parameter gain, not a joint's) and is
#: an order of magnitude slower per sample.
DEFAULT_EXCLUDED = ("adaptive",)

#: Random trials of each candidate's tuning before TPE: a third of the default 15 trials. With the
#: truth tuning's ten, TPE had five trials left, and on the benchmark's Panda log with model error and
#: logging artefacts the selection's median-joint error rose from 52.2 to 59.5 mrad/s.
SELECTION_STARTUP_TRIALS = 5

#: Horizons tried for the reference (s), ratio about 1.4.
HORIZONS = (0.016, 0.024, 0.034, 0.048, 0.068, 0.096, 0.136, 0.19, 0.27, 0.38)
#: Degrees tried for the reference's polynomial.
DEGREES = (2, 3)
#: Range of the reference's true RMS error as a multiple of its estimate (module docstring): measured 0.85-1.62 on
#: the benchmark's logs, taken with a margin.
REFERENCE_ERROR_RANGE = (0.8, 1.8)
#: The reference's error is taken as at least this fraction of its RMS velocity: below it, approximations its error
#: estimate leaves out (the first-order integration of the torque-driven motion, the extrapolated bias of the
#: shortest horizon) dominate; on a noise-free servo log they were 5e-5 of it while the estimate said 2e-7.
RESOLUTION_FLOOR = 1e-3


def _forward_weights(t: np.ndarray, usable: np.ndarray, horizon: float, degree: int, m: int):
    """Weights ``(N, m)`` on rows ``i+1 .. i+m`` of the slope at ``t_i`` of the forward fit; rows without a fit get NaN.

    Compiled (:func:`rovo._compiled.fits.forward_weights`) when numba is there, else in NumPy.
    """
    from rovo._compiled import compiled, loops

    if compiled():
        idx, w = np.empty((t.size, m), dtype=np.int64), np.empty((t.size, m))
        loops().forward_weights(np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(usable), float(horizon),
                                int(degree), int(m), idx, w)
        return idx, w
    return _forward_weights_numpy(t, usable, horizon, degree, m)


def _forward_weights_numpy(t: np.ndarray, usable: np.ndarray, horizon: float, degree: int, m: int):
    """:func:`_forward_weights` in NumPy: ``(N, m, degree + 1)`` arrays, one batched inverse."""
    N = t.size
    offsets = np.arange(1, m + 1)
    idx = np.minimum(np.arange(N)[:, None] + offsets[None, :], N - 1)
    tau = t[idx] - t[:, None]
    mask = (np.arange(N)[:, None] + offsets[None, :] < N) & usable[idx] & (tau > 0) & (tau <= horizon)
    x = np.where(mask, tau / horizon, 0.0)
    X = x[..., None] ** np.arange(degree + 1)
    X *= mask[..., None]
    A = np.einsum("nmi,nmj->nij", X, X)
    ok = mask.sum(axis=1) >= degree + 3
    ok &= x.max(axis=1) >= 0.8  # the fit reaches most of its horizon (not cut by the log's end or a long gap)
    w = np.full((N, m), np.nan)
    if np.any(ok):
        Ainv = np.linalg.inv(A[ok])
        w[ok] = np.einsum("nj,nmj->nm", Ainv[:, 1, :], X[ok]) / horizon
    return idx, w


@dataclass(frozen=True)
class Reference:
    """The truth-free reference velocity of a log (module docstring).

    Attributes
    ----------
    v : ndarray, shape (N, n)
        Reference velocity per row (rad/s), NaN where not defined.
    rows : ndarray of bool, shape (N,)
        Rows scored (after the warm-up, before the last horizon).
    noise_ms, bias_ms : ndarray, shape (n,)
        The reference's mean-square noise (from σ and its weights) and its
        estimated squared bias over the scored rows ((rad/s)²).
    horizon : ndarray, shape (n,)
        Horizon used per joint (s).
    degree : ndarray of int, shape (n,)
        Degree of the polynomial per joint.
    sigma : ndarray, shape (n,)
        Position noise σ used, quantisation included (rad).
    """

    v: np.ndarray
    rows: np.ndarray
    noise_ms: np.ndarray
    bias_ms: np.ndarray
    horizon: np.ndarray
    degree: np.ndarray
    sigma: np.ndarray

    @property
    def error_rms(self) -> np.ndarray:
        """The reference's own estimated RMS error per joint (rad/s), :math:`r`."""
        return np.sqrt(self.noise_ms + self.bias_ms)

    @property
    def resolution(self) -> np.ndarray:
        r"""Per joint, the smallest RMS error the reference tells from zero (rad/s): :math:`\sqrt{r_{hi}^2 - r_{lo}^2}`."""
        lo, hi = REFERENCE_ERROR_RANGE
        return self.error_rms * math.sqrt(hi**2 - lo**2)

    def mean_square(self, v_hat) -> np.ndarray:
        """Per joint, the mean square of ``v_hat - v`` over the scored rows ((rad/s)²)."""
        d = np.asarray(v_hat)[self.rows] - self.v[self.rows]
        return np.mean(d**2, axis=0)

    def error_estimate(self, mean_square) -> np.ndarray:
        r"""The estimated RMS error (rad/s) of an estimate whose :meth:`mean_square` is ``mean_square``: :math:`\sqrt{D^2 - r^2}`."""
        return np.sqrt(np.maximum(np.asarray(mean_square) - self.noise_ms - self.bias_ms, 0.0))

    def error_bound(self, mean_square) -> np.ndarray:
        """An upper bound of the RMS error (rad/s): :math:`D + r_{hi}`, the triangle inequality (module docstring)."""
        return np.sqrt(np.asarray(mean_square)) + REFERENCE_ERROR_RANGE[1] * self.error_rms


def _torque_motion(model, t: np.ndarray, q: np.ndarray, tau: np.ndarray):
    r"""The motion the applied torque drives through the inertia and the viscous friction: :math:`H(q)\dot u + F u = \tau`.

    Integrated along the logged positions from rest (implicit Euler in ``u``,
    trapezoidal in ``x``), the torque of row *i - 1* held over the interval:
    returns ``x`` (rad) and its rate ``u`` (rad/s) at the rows. Gravity,
    Coriolis and the drift of ``u`` are smooth and left to the polynomial.
    """
    from rovo._compiled import compiled, loops

    H = model.H(q)
    F = np.asarray(model.F, dtype=float)
    N, n = q.shape
    x = np.zeros((N, n))
    u = np.zeros((N, n))
    if compiled():  # the same recursion, compiled (rovo._compiled.fits.torque_motion)
        F = np.broadcast_to(F, (n, n))
        loops().torque_motion(np.ascontiguousarray(H, dtype=float), np.ascontiguousarray(F), t,
                              np.ascontiguousarray(tau, dtype=float), x, u)
        return x, u
    dts = np.diff(t)
    for i in range(1, N):
        d = dts[i - 1]
        u[i] = np.linalg.solve(H[i - 1] + d * F, H[i - 1] @ u[i - 1] + d * tau[i - 1])
        x[i] = x[i - 1] + 0.5 * d * (u[i - 1] + u[i])
    return x, u


def _apply(w: np.ndarray, idx: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """``out[i, j] = sum_k w[i, k] Y[idx[i, k], j]``: the fit of every column of ``Y``."""
    from rovo._compiled import compiled, loops

    if compiled():
        out = np.empty((w.shape[0], Y.shape[1]))
        loops().apply_weights(w, idx, np.ascontiguousarray(Y, dtype=float), out)
        return out
    return np.stack([np.einsum("nm,nm->n", w, Y[idx, j]) for j in range(Y.shape[1])], axis=1)


def _weight_stats(w, pw, rows):
    """Mean over the good rows of sum w^2, over the rows good for both of sum (w - pw)^2; the two masks."""
    from rovo._compiled import compiled, loops

    good, both = np.empty(rows.shape, dtype=bool), np.empty(rows.shape, dtype=bool)
    if compiled():
        mean_w2, mean_d2 = loops().weight_stats(w, pw, np.ascontiguousarray(rows), good, both)
        return mean_w2, mean_d2, good, both
    good = rows & np.isfinite(w[:, 0])
    both = good & np.isfinite(pw[:, 0])
    width = max(w.shape[1], pw.shape[1])  # beyond a fit's width its weights are 0
    w0, pw0 = (np.pad(np.nan_to_num(a), ((0, 0), (0, width - a.shape[1]))) for a in (w, pw))
    return (float(np.mean(np.sum(w0[good] ** 2, axis=1))), float(np.mean(np.sum((w0[both] - pw0[both]) ** 2, axis=1))),
            good, both)


def _width(horizon: float, m: int, longest: float) -> int:
    """The rows a fit of ``horizon`` may span: the longest horizon's ``m`` scaled down, with the same margin."""
    return int(math.ceil((m - 2) * horizon / longest)) + 2


def _candidates(t, q, usable, rows, sigma, horizons, p: int, m: int, motion, weights=None) -> list:
    """``[horizon, v, noise_ms, bias_ms]`` of the degree-``p`` fits at every horizon (module docstring).

    ``motion``: ``(x, u)`` of :func:`_torque_motion` to take the fit's error
    on the torque-driven motion out, or ``None``. ``weights``: a dict caching
    :func:`_forward_weights` by ``(horizon, p)`` across calls.
    """
    n = q.shape[1]
    weights = {} if weights is None else weights
    prev = None
    cands = []
    for h in horizons:
        if (h, p) not in weights:
            weights[(h, p)] = _forward_weights(t, usable, h, p, min(m, _width(h, m, max(horizons))))
        idx, w = weights[(h, p)]
        v = _apply(w, idx, q)
        if motion is not None:  # the fit's error on the torque-driven motion, known exactly: remove it
            X, U = motion
            v = v - (_apply(w, idx, X) - U)
        mean_w2, mean_d2, good, both = _weight_stats(w, w if prev is None else prev[1], rows)
        noise = sigma**2 * mean_w2
        growth = np.full(n, np.nan)
        if prev is not None:
            pv, pw, ph = prev
            excess = np.mean((v[both] - pv[both]) ** 2, axis=0) - sigma**2 * mean_d2
            growth = np.maximum(excess, 0.0) / (1.0 - (ph / h) ** p) ** 2  # b(h)^2 from b(h) - b(ph)
        cands.append([h, v, noise, growth])
        prev = (v, w, h)
    # the first horizon's bias from the second's, scaled by (h1/h2)^p
    if len(cands) > 1:
        cands[0][3] = cands[1][3] * (cands[0][0] / cands[1][0]) ** (2 * p)
    else:
        cands[0][3] = np.zeros(n)
    return cands


def forward_reference(log: Log, sigma, *, model=None, warmup: float = WARMUP_S, horizons=HORIZONS,
                      degrees=DEGREES, inspection=None) -> Reference:
    """The forward local-polynomial reference of ``log`` with position noise ``sigma`` (rad, per joint; module docstring).

    Given ``model``, the fit's error on the motion the applied torque drives
    through the inertia and the viscous friction is taken out (module
    docstring) where that lowers the reference's estimated error: per joint
    the fit with the smallest estimated noise plus squared bias is kept, with
    the correction or without it (a wrong model, e.g. an identified negative
    damping whose torque-driven motion grows without bound, is not used).
    The log's period and repeated rows are ``inspection``'s
    (:func:`~rovo.logs.inspection.inspect_log`), measured here if not given.
    """
    from rovo.logs.inspection import inspect_log

    t, q = log.t, log.q
    N, n = q.shape
    sigma = np.broadcast_to(np.asarray(sigma, dtype=float), (n,)).copy()
    inspection = inspection or inspect_log(log)
    P = inspection.grid.period
    usable = np.ones(N, dtype=bool)
    usable[inspection.repeated] = False
    horizons = [h for h in horizons if h >= 5 * P and h <= 0.1 * (t[-1] - t[0])] or [max(5 * P, min(horizons))]
    m = int(math.ceil(max(horizons) / P * 1.1)) + 2
    rows = (t >= t[0] + warmup) & (t <= t[-1] - 1.05 * max(horizons))
    if rows.sum() < 50:
        raise ValueError(f"the log is too short for a truth-free reference: {rows.sum()} rows after a {warmup:g} s "
                         f"warm-up and before the last {max(horizons):g} s (give a longer log)")
    families = [None]  # the plain fit, and given a model the fit with the torque-driven motion taken out
    if model is not None:
        with np.errstate(all="ignore"):
            motion = _torque_motion(model, t, q, log.tau)
        if np.all(np.isfinite(motion[0])) and np.all(np.isfinite(motion[1])):
            families.append(motion)
    best = None  # per joint: (estimated ms, v, noise_ms, bias_ms, horizon, degree)
    weights = {}  # the fits' weights, shared by the two families
    for motion in families:
        for p in degrees:
            cands = _candidates(t, q, usable, rows, sigma, horizons, p, m, motion, weights)
            for h, v, noise, bias in cands:
                total = noise + bias
                if best is None:
                    best = [[total[j], v[:, j], noise[j], bias[j], h, p] for j in range(n)]
                    continue
                for j in range(n):
                    if total[j] < best[j][0]:
                        best[j] = [total[j], v[:, j], noise[j], bias[j], h, p]
    v = np.stack([b[1] for b in best], axis=1)
    rows = rows & np.all(np.isfinite(v), axis=1)
    floor = (RESOLUTION_FLOOR * np.sqrt(np.mean(v[rows] ** 2, axis=0))) ** 2  # what the estimates above do not see
    bias = np.maximum(np.array([b[3] for b in best]), floor)
    return Reference(v, rows, np.array([b[2] for b in best]), bias,
                     np.array([b[4] for b in best]), np.array([b[5] for b in best], dtype=int), sigma)


@dataclass
class JointChoice:
    """What was chosen for one joint.

    Attributes
    ----------
    joint : int
        Index of the joint (0-based).
    name : str
        Its name.
    method : str
        The chosen registered estimator.
    keywords : dict
        Its parameters (the full keyword set of the trial best for this joint).
    rms : float
        Its estimated RMS error on the log (rad/s); meaningful only where :attr:`resolved`.
    rms_bound : float
        An upper bound of its RMS error (rad/s), :meth:`Reference.error_bound`.
    resolution : float
        The smallest error the log's reference tells from zero (rad/s), :attr:`Reference.resolution`.
    ranking : list of (str, float)
        Every method with its estimated RMS error on this joint, best first.
    """

    joint: int
    name: str
    method: str
    keywords: dict
    rms: float
    rms_bound: float
    resolution: float
    ranking: list

    @property
    def resolved(self) -> bool:
        """Whether the estimate :attr:`rms` is above the reference's resolution (else it cannot be told from zero)."""
        return self.rms >= self.resolution

    def describe(self) -> str:
        """The estimated error in words, in mrad/s: never a bare 0 (module docstring)."""
        if self.resolved:
            return f"estimated RMS error {1e3 * self.rms:.3g} mrad/s (at most {1e3 * self.rms_bound:.3g})"
        return (f"RMS error below what the log's reference resolves ({1e3 * self.resolution:.3g} mrad/s; at most "
                f"{1e3 * self.rms_bound:.3g})")


@dataclass
class Selection:
    """The outcome of :func:`select_estimator`: a choice per joint, the scores, and the reference they rest on."""

    model: object
    n_dof: int
    choices: list
    reference: Reference
    noise: object
    tunings: dict = field(default_factory=dict)
    seconds: float = 0.0

    @property
    def methods(self) -> list:
        """The chosen method of every joint."""
        return [c.method for c in self.choices]

    @property
    def rms(self) -> np.ndarray:
        """The estimated RMS error of every joint's choice (rad/s)."""
        return np.array([c.rms for c in self.choices])

    @property
    def rms_bound(self) -> np.ndarray:
        """An upper bound of :attr:`rms` per joint (rad/s)."""
        return np.array([c.rms_bound for c in self.choices])

    def scores(self) -> dict:
        """Per method, the estimated RMS error (rad/s) on each joint of its trial best for that joint."""
        out = {}
        for c in self.choices:
            for name, value in c.ranking:
                out.setdefault(name, np.full(self.n_dof, np.nan))[c.joint] = value
        return out

    def groups(self) -> list:
        """``(method, keywords, joints)``: the full estimators to run (module :mod:`rovo.observers.per_joint`)."""
        out = []
        for c in self.choices:
            spec = get(c.method)
            if not spec.needs_model:  # joints independent: merge the per-joint parameters into vectors
                shared = {k: v for k, v in c.keywords.items() if not _per_joint(spec, k)}
                for g in out:
                    if g[0] == c.method and all(_same(g[3].get(k), v) for k, v in shared.items()):
                        g[2].append(c.joint)
                        break
                else:
                    out.append([c.method, None, [c.joint], shared])
            else:
                for g in out:
                    if g[0] == c.method and g[1] is not None and _same_keywords(g[1], c.keywords):
                        g[2].append(c.joint)
                        break
                else:
                    out.append([c.method, dict(c.keywords), [c.joint], None])
        result = []
        for method, keywords, joints, shared in out:
            if keywords is None:  # merged model-free group
                spec = get(method)
                keywords = dict(shared)
                for p in spec.parameters:
                    if p.per_joint and p.name in self.choices[joints[0]].keywords:
                        vec = [_entry(self.choices[joints[0]].keywords[p.name], joints[0])] * self.n_dof
                        for j in joints:
                            vec[j] = _entry(self.choices[j].keywords[p.name], j)
                        keywords[p.name] = vec
            result.append((method, keywords, tuple(joints)))
        return result

    def streaming(self, dt: float):
        """A ready :class:`~rovo.observers.per_joint.PerJointEstimator` at nominal period ``dt`` (s)."""
        from rovo.observers.per_joint import PerJointEstimator

        parts = [(get(m).stream(self.model, dt=dt, n_dof=self.n_dof, **kw), joints) for m, kw, joints in self.groups()]
        return PerJointEstimator(parts, dt)

    def estimate(self, log: Log, v0=None) -> np.ndarray:
        """The velocity estimate ``(N, n)`` of ``log``, each joint's column from its chosen estimator (offline).

        A model-free group runs as one compiled pass over the log where numba
        is installed (:func:`rovo.observers.batched.run_batch`: the stream's own
        step, equal to it to rounding), else, like the others, as the stream.
        """
        v = np.empty((len(log), self.n_dof))
        for method, kw, joints in self.groups():
            v[:, list(joints)] = _group_estimate(self.model, log, method, kw, v0)[:, list(joints)]
        return v

    def explain(self, joint_names=None) -> list:
        """One line per joint: every method's estimated RMS error, best first (below the resolution: ``<`` it)."""
        lines = []
        for c in self.choices:
            ranked = ", ".join(f"{m} {1e3 * r:.3g}" if r >= c.resolution else f"{m} <{1e3 * c.resolution:.3g}"
                               for m, r in c.ranking)
            lines.append(f"{c.name}: {ranked}  (mrad/s)")
        return lines


def _group_estimate(model, log: Log, method: str, keywords: dict, v0) -> np.ndarray:
    """One group's estimate: a compiled pass for a model-free method with a kernel, else the streaming loop.

    Where the pass would differ from the stream in more than rounding (a
    non-finite estimate, an explicit gain the stream refuses on a long
    interval), the stream runs and says what it refuses.
    """
    from rovo._compiled import compiled
    from rovo.observers.base import EXPLICIT_LIMIT
    from rovo.observers.batched import KERNELS, run_batch, run_savitzky_golay
    from rovo.observers.whole_log import estimate_velocities

    if compiled() and method in KERNELS and v0 is None and len(log) > 1:
        if method == "savitzky-golay":
            out = run_savitzky_golay(log.t, log.q, [keywords["window"]], [keywords["degree"]])[:, :, 0]
        else:
            est = get(method).build(None, n_dof=log.n_dof, **keywords)
            gains = est.explicit_gains().values()
            out = None if any(np.max(g) * np.max(np.diff(log.t)) >= EXPLICIT_LIMIT for g in gains) else \
                run_batch(est, log.t, log.q)[:, :, 0]
        if out is not None and np.all(np.isfinite(out)):
            return out
    return estimate_velocities(model, log, method, v0=v0, **keywords)


def _per_joint(spec, name: str) -> bool:
    return any(p.name == name and p.per_joint for p in spec.parameters)


def _entry(value, j: int) -> float:
    return float(value[j]) if np.ndim(value) else float(value)


def _same(a, b) -> bool:
    return np.array_equal(np.asarray(a, dtype=object), np.asarray(b, dtype=object))


def _same_keywords(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)


def noise_keywords(method: str, noise) -> dict:
    """The position-noise parameters of ``method`` held at the log's σ and encoder step (module docstring)."""
    step = np.nan_to_num(np.asarray(noise.step, dtype=float), nan=0.0)
    sigma = np.asarray(noise.sigma, dtype=float)
    sigma_total = np.asarray(noise.sigma_total, dtype=float)
    floor = 1e-7
    names = {p.name for p in get(method).parameters}
    if {"sigma", "quantum"} <= names:  # Kalman filters: R = sigma^2 + quantum^2/12
        return {"sigma": np.maximum(sigma, floor).tolist(), "quantum": step.tolist()}
    if "sigma_q" in names:  # EKFs: the whole measurement error
        return {"sigma_q": np.maximum(sigma_total, 1e-5).tolist()}
    return {}


def select_estimator(model, log: Log, *, methods=None, n_trials: int = 15, seconds_per_method: float | None = 60.0,
                     seed: int = 0, warmup: float = WARMUP_S, joint_names=None, progress=None,
                     inspection=None, report=None) -> Selection:
    """Choose, per joint, an estimator and its parameters from ``log`` alone (module docstring).

    Parameters
    ----------
    model : ArmModel or None
        The arm's model (``None``: model-free methods only).
    log : Log
        The robot's log (positions and applied torques); repeated rows and
        jitter may be left in.
    methods : sequence of str, optional
        Candidates (default every registered method but :data:`DEFAULT_EXCLUDED`,
        and without a model only the model-free ones).
    n_trials : int
        Parameter sets tried per model-based method (a log grid screened on a
        prefix of the log, :mod:`rovo.tuning.grid_search`); the model-free
        methods are searched per joint on their own grid.
    seconds_per_method, seed : optional
        Accepted for the callers of the former random search; the grid search
        is deterministic and its cost known in advance, so both are unused.
    warmup : float
        Seconds at the start left out of the scores.
    joint_names : sequence of str, optional
        Names for the report (default the model's, else ``q1..qn``).
    progress : callable, optional
        Called as ``progress(method, seconds)`` after each method.
    report : callable, optional
        A :data:`~rovo._util.progress.ProgressCallback`, ``report(fraction, detail)``:
        the fraction of the selection done and what it does (method, what
        is being scored, the time left), e.g. a :class:`~rovo._util.progress.Progress` task's.
    inspection : Inspection, optional
        What :func:`~rovo.logs.inspection.inspect_log` measured of ``log``
        (its timing, repeated rows and encoder noise), if the caller has it;
        measured here otherwise. The log is measured once either way.

    Returns
    -------
    Selection
    """
    from rovo.logs.inspection import inspect_log

    if not isinstance(log, Log):
        raise ValueError(f"log must be a rovo.logs.Log, got {type(log).__name__}")
    n = log.n_dof
    if model is not None and model.n_dof != n:
        raise ValueError(f"the log has {n} joints but the model has {model.n_dof}")
    if model is not None:
        from rovo.observers.whole_log import check_model_on_log

        check_model_on_log(model, log)
    start = time.perf_counter()
    inspection = inspection or inspect_log(log)
    noise = inspection.noise  # encoder step and noise, measured without the repeated rows
    ref = forward_reference(log, noise.sigma_total, model=model, warmup=warmup, inspection=inspection)
    if methods is None:
        methods = [m for m in REGISTRY if m not in DEFAULT_EXCLUDED and (model is not None or not get(m).needs_model)]
    for m in methods:
        if get(m).needs_model and model is None:
            raise ValueError(f"method {m!r} needs a model of the arm")
    if joint_names is None:
        joint_names = (model.joint_names if model is not None else None) or [f"q{k}" for k in range(1, n + 1)]

    per_method, tunings = _search_methods(model, log, ref, noise, methods, n_trials, warmup, progress, report)
    if not per_method:
        raise ValueError("no estimator could be run on this log")

    choices = _choices(per_method, ref, joint_names, n)
    return Selection(model, n, choices, ref, noise, tunings, time.perf_counter() - start)


def _search_methods(model, log, ref, noise, methods, n_trials, warmup, progress, report):
    """Per method the ``(keywords, per-joint mean square)`` pairs of its search (:mod:`rovo.tuning.grid_search`)."""
    from rovo.tuning.estimators import EstimatorTuning
    from rovo.tuning.grid_search import Budget, Scorer, model_based_pairs, model_free_pairs

    from rovo.tuning.grid_search import prefix_rows

    score = Scorer(np.ascontiguousarray(np.nan_to_num(ref.v)), np.ascontiguousarray(ref.rows), prefix_rows(log, warmup))
    budget = Budget(methods, report)
    per_method, tunings = {}, {}
    for m in sorted(methods, key=lambda m: get(m).needs_model):  # model-free first: their scores screen the others'
        t0 = time.perf_counter()
        fixed = noise_keywords(m, noise)
        budget.say(m, 0.0, "starting")
        if get(m).needs_model:
            pairs = model_based_pairs(m, model, log, score, fixed, n_trials, warmup, budget)
        else:
            pairs = model_free_pairs(m, log, score, fixed, budget)
        pairs = [(kw, ms) for kw, ms in pairs if np.all(np.isfinite(ms))]
        budget.finished(m)
        if pairs:
            per_method[m] = pairs
            scores = [float(np.mean(np.log(np.maximum(ms, 1e-30)))) for _, ms in pairs]
            best = int(np.argmin(scores))
            tunings[m] = EstimatorTuning(m, pairs[best][0], scores[best], len(pairs),
                                         [(kw, sc) for (kw, _), sc in zip(pairs, scores)])
        if progress is not None:
            progress(m, time.perf_counter() - t0)
    return per_method, tunings


def _choices(per_method, ref, joint_names, n) -> list:
    """Per joint the method and parameters of the least mean square, every method ranked."""
    choices = []
    for j in range(n):
        ranking = []
        for m, pairs in per_method.items():
            kw, ms = min(pairs, key=lambda pair: pair[1][j])  # the trial best for this joint
            ranking.append((m, float(ref.error_estimate(ms)[j]), float(ms[j]), kw, float(ref.error_bound(ms)[j])))
        ranking.sort(key=lambda r: r[2])
        m, rms, _, kw, bound = ranking[0]
        choices.append(JointChoice(j, joint_names[j], m, dict(kw), rms, bound, float(ref.resolution[j]),
                                   [(r[0], r[1]) for r in ranking]))
    return choices
