r"""Parameter identification from logs of positions and torques: filtering, stacked least squares, errors.

The model is linear in its parameters (Property 5, (2.14)),

.. math::

    \tau = Y(q, \dot q, \ddot q)\,\theta
         = Y_e(q, \dot q, \ddot q)\,\theta_e + Y_h(q, \dot q, \ddot q)\,\theta_h ,

with :math:`\theta_e` the parameters to estimate (``params``, or their base
combinations, :mod:`rovo.identification.base_parameters`) and
:math:`\theta_h` the others, held at the model's values. This is the same
regressor the adaptive observer of chapter 4 uses (``model.regressor``), so
an identified model is directly a model for the observers.

**Signals (offline, zero-phase).** A log holds noisy positions
:math:`q_n(t_i)` and the torque :math:`\tau_i` held from :math:`t_i` to
:math:`t_{i+1}` (SPEC 0). Velocity and acceleration are not measured; they
come from a zero-phase low-pass :math:`L` of the positions:
:math:`\bar q = L q_n` is a 4th-order Butterworth low-pass
(``scipy.signal.butter``) run forwards and backwards
(``scipy.signal.sosfiltfilt``), so it has no phase lag and a flat
passband, and :math:`\dot{\bar q}, \ddot{\bar q}` are the first and second
derivatives of a 7-point quartic Savitzky–Golay fit to :math:`\bar q`
(``scipy.signal.savgol_filter``; exact for quartics, so on the band-limited
:math:`\bar q` its error is ~1e-6 relative). Because :math:`L` is linear
and time-invariant, :math:`\frac{d}{dt}Lq = L\dot q` and
:math:`\frac{d^2}{dt^2}Lq = L\ddot q`: the filtered derivatives are the
filtered true derivatives plus filtered noise. The **same** :math:`L` is
then applied to the torque and to every column of the regressor computed
from the filtered signals (the filtered-regressor formulation),

.. math::

    L\tau = L\big[Y(\bar q, \dot{\bar q}, \ddot{\bar q})\big]\,\theta ,

so both sides of :math:`\tau = Y\theta` are filtered alike: the torque of a
motion of bandwidth :math:`f_e` has content up to several times
:math:`f_e` (products such as :math:`\dot q^2` or :math:`\cos q\,\ddot q`
add frequencies), which :math:`L` removes from both sides at once instead of
from the torque only. What is left is exact for the terms linear in the
state and accurate to the (small) motion above the cut-off for the others.
Filtering the torque also removes the part of it that the controller
derived from the measurement noise, which the filtered positions cannot
explain.

*Zero-order hold.* The torque acting on :math:`[t_i, t_{i+1})` is
:math:`\tau_i`. The staircase is averaged over the window
:math:`[t_i - \Delta/2, t_i + \Delta/2]` centred on the sample, which for a
uniform log is :math:`(\tau_{i-1} + \tau_i)/2`; this box average is a
zero-phase filter with gain :math:`1 - (\omega\Delta)^2/24` in the band, so
the torque row at :math:`t_i` and the regressor row at :math:`t_i` describe
the same instant. (Taking :math:`\tau_i` itself would delay the torque by
half a period, a 2 ms shift at 250 Hz that biases the friction estimate by a
few per cent.) Logs whose sampling period varies by more than 0.1 % are
resampled to their median period first: the positions by a cubic spline,
the torque by the exact box average of its staircase.

*Cut-off.* The cut-off trades the noise let into the accelerations (whose
variance grows as :math:`f_c^5` for white position noise) against the
motion it removes. By default it is chosen from the data: the Welch
spectrum (Blackman–Harris window) of each joint's detrended position has a
white noise floor (the median level above :math:`f_s/4`); the excitation
band edge :math:`f_e` is the highest frequency where the spectrum is 30 dB
above that floor, and :math:`f_c = 2 f_e` (at most :math:`0.2 f_s`, at
least 1 Hz), where the Butterworth passes the excitation with an error below
0.4 % at :math:`f_e` and 1e-4 below :math:`0.3 f_c`. The first and last
``edge`` samples, where the filter's transient (the length after which its
impulse response keeps less than 1e-8 of its energy) is not over, are
dropped.

**Least squares.** The rows of every log are stacked. A first ordinary
least-squares pass gives each joint's residual standard deviation
:math:`\sigma_j`; rows of joint :math:`j` are divided by :math:`\sigma_j`
(weighted least squares: a wrist's small torques weigh as much as the
shoulder's) and each column is scaled to unit root-mean-square, giving the
stacked regressor :math:`Z` and target :math:`z`;
:math:`\hat\beta = \arg\min\|z - Z\beta\|`. The reported **condition number**
is :math:`\kappa(Z) = s_{max}/s_{min}`: 1 for orthogonal columns, large when
the data move two parameters' columns together. A rank-deficient :math:`Z`
(:math:`s_{min} < 10^{-10}s_{max}`) is an error naming the parameters in
its null space.

**Standard errors.** The residuals are not white: they are filtered noise,
correlated over the filter's impulse response. The covariance is the
sandwich (heteroskedasticity- and autocorrelation-consistent, Newey–West)
estimate

.. math::

    \mathrm{Cov}(\hat\beta) = A^{-1} B A^{-1}, \quad A = Z^T Z, \quad
    B = \sum_{|l| \le M} \Big(1 - \frac{|l|}{M+1}\Big) \sum_i s_i s_{i+l}^T,
    \quad s_i = \sum_j Z_{ij}^T e_{ij},

with the lag window :math:`M` twice the filter's ``edge`` length and the
sum over lags within each log only (logs are independent), times
:math:`N/(N - p)`. It needs no model of the noise and is exact in the limit
of long logs. On simulated PUMA logs (``tests/identification/test_identification.py``) the
true values lie within two reported standard errors on every seed, and
within one on 70–90 % of them: the errors are honest, slightly conservative.

**Excitation.** A parameter is reported as *not excited* when its standard
error exceeds 10 % of its scale, :math:`\max(|\hat\theta_j|, |\theta_j|,
\theta^{1\%}_j)`, where :math:`\theta_j` is the model's value and
:math:`\theta^{1\%}_j` the value whose torque on random states (those of
:mod:`~rovo.identification.base_parameters`) is 1 % of the model's torque
there — the last term gives a scale to parameters whose value is zero, like
a payload's products of inertia. The thesis's friction coefficients were
identified (3.5.1) by an integral recursive least-squares algorithm; the
recursive form here is :mod:`rovo.identification.recursive`.

The steps live in sibling modules: :mod:`~rovo.logs.smoothing`
(signals), :mod:`~rovo.identification.least_squares` (rows, covariance),
:mod:`~rovo.identification.diagnostics` (excitation),
:mod:`~rovo.identification.selection` (parameter names) and
:mod:`~rovo.identification.results` (the records); this module runs them.
"""

from __future__ import annotations

import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import optimize

from rovo.logs.log import Log
from rovo.logs.csv import read_log
from rovo.identification.base_parameters import BaseParameters, base_parameters
from rovo.identification.diagnostics import COND_WARN, DEAD_COLUMN, EXCITATION_RATIO, NOISE_SHARE, _noise_share, _reference_rms, _scales
from rovo.identification.errors import IdentificationError, IdentificationWarning
from rovo.logs.smoothing import ORDER, FilterSettings, Smoothed, SmoothingError, choose_cutoff, smooth, smooth_segments
from rovo.identification.least_squares import RANK_TOL, _hac, _rows
from rovo.identification.recursive import RecursiveLeastSquares
from rovo.identification.results import Fit, IdentificationResult
from rovo.identification.selection import resolve_params

__all__ = [
    "FilterSettings",
    "Fit",
    "IdentificationError",
    "IdentificationResult",
    "IdentificationWarning",
    "Smoothed",
    "choose_cutoff",
    "identify",
    "predict",
    "resolve_params",
    "smooth",
]


def _as_logs(model, logs, names):
    if isinstance(logs, (Log, str, Path)):
        logs = [logs]
    logs = list(logs)
    if not logs:
        raise IdentificationError("logs: give at least one log")
    out, labels = [], []
    for k, item in enumerate(logs):
        label = names[k] if names is not None else (str(item) if isinstance(item, (str, Path)) else f"log {k + 1}")
        if isinstance(item, (str, Path)):
            item = read_log(item, model.n_dof)  # LogError names the file
        if not isinstance(item, Log):
            raise IdentificationError(f"logs: entry {k + 1} must be a rovo.logs.Log or a path, got {type(item).__name__}")
        if item.n_dof != model.n_dof:
            raise IdentificationError(f"{label}: has {item.n_dof} joints but {model.name!r} has {model.n_dof}")
        out.append(item)
        labels.append(label)
    return out, labels


@dataclass(frozen=True)
class _Columns:
    """The model's regressor columns of an identification: those asked for, those estimated, those held."""

    selected: list[int]
    estimated: list[int]
    held: list[int]


def _columns(model, params, base) -> _Columns:
    """Columns of ``params``, of their base parameters (``base.independent``), and of every other parameter."""
    names_all = list(model.param_names)
    selected = [names_all.index(p) for p in params]
    held = [k for k in range(len(names_all)) if k not in selected]
    return _Columns(selected, [selected[k] for k in base.independent], held)


def _check_method(method: str, forgetting) -> None:
    if method not in ("batch", "recursive"):
        raise IdentificationError(f"method must be 'batch' or 'recursive', got {method!r}")
    if not (isinstance(forgetting, (int, float)) and 0 < forgetting <= 1):
        raise IdentificationError(f"forgetting must be in (0, 1], got {forgetting!r}")
    if method == "batch" and forgetting != 1:
        raise IdentificationError("forgetting applies to method='recursive' only")


def _base_of(model, params) -> tuple[BaseParameters, list[str]]:
    """The base parameters of ``params`` and what the user should know about them (notes)."""
    base = base_parameters(model, params)
    if base.rank == 0:
        raise IdentificationError(f"params: none of {list(params)} changes the torque of {model.name!r}")
    info = []
    if not base.full_rank:
        dep = [params[k] for k in base.dependent if k not in base.no_effect]
        if dep:
            info.append(f"{len(params)} parameters have {base.rank} identifiable combinations (base parameters): "
                        f"{', '.join(dep)} enter only through others")
        if base.no_effect:
            info.append(f"{', '.join(params[k] for k in base.no_effect)} never change the torque and are not estimated")
    return base, info


@contextmanager
def _as_identification_error():
    """A log the filter refuses (too short, a cut-off outside (0, fs/2)) as an :class:`IdentificationError`."""
    try:
        yield
    except SmoothingError as exc:
        raise IdentificationError(str(exc)) from None


@_as_identification_error()
def _smooth_logs(logs, labels, cutoff, order) -> tuple[list[Smoothed], list[str], list[str]]:
    """Every log filtered at one cut-off (chosen from the data unless given): ``(smoothed, warnings, notes)``."""
    notes, info = [], []
    if cutoff is None:
        cutoff, reason, moving = choose_cutoff(logs, labels)
        if not moving:
            notes.append("the positions show no motion above their noise floor (a log at rest?): "
                         "nothing but gravity can be identified from it")
    else:
        reason = "given"
        cutoff = float(cutoff)
    smoothed = []
    for log, lab in zip(logs, labels):
        pieces, split = smooth_segments(log, cutoff, order=order, name=lab, reason=reason)
        smoothed += pieces
        info += split
    if any(s.resampled for s in smoothed):
        info.append("resampled to a uniform period: " + ", ".join(s.name for s in smoothed if s.resampled))
    rates = [s.settings.fs for s in smoothed]
    if max(rates) > (1 + 1e-6) * min(rates):  # beyond the rounding of timestamps far from zero
        info.append(f"logs have different rates {sorted({float(f'{r:.6g}') for r in rates})} Hz; each is filtered at its own")
    return smoothed, notes, info


@dataclass(frozen=True)
class _Scaled:
    """The stacked rows weighted per joint and scaled per column (module docstring, "Least squares")."""

    Z: np.ndarray  # (N, n, r)
    z: np.ndarray  # (N, n)
    scale: np.ndarray  # (r,), Z = X / sigma / scale
    sigma: np.ndarray  # (n,), residual level per joint of the first pass
    condition_number: float


def _scaled_rows(X, y, reference_rms, labels) -> _Scaled:
    """Pass 1 (ordinary least squares for each joint's residual level) and pass 2's weighted, scaled rows.

    Raises for a column the logs do not excite at all and for a rank-deficient stack.
    """
    N, n, r = X.shape
    if N * n <= r:
        raise IdentificationError(f"logs: {N * n} torque rows cannot determine {r} parameters")
    colrms = np.sqrt(np.mean(X**2, axis=(0, 1)))
    dead = [labels[k] for k in range(r) if not colrms[k] > DEAD_COLUMN * reference_rms[k]]
    if dead:
        raise IdentificationError(f"logs do not excite {', '.join(dead)} at all (their regressor columns are zero): "
                                  "the joints they act on do not move")
    beta0 = np.linalg.lstsq((X / colrms).reshape(-1, r), y.reshape(-1), rcond=None)[0]
    e0 = y - (X / colrms) @ beta0
    sigma = np.sqrt(np.mean(e0**2, axis=0))
    floor = max(float(np.max(sigma)) * 1e-6, 1e-12)
    sigma = np.maximum(sigma, floor)
    Xw, yw = X / sigma[:, None], y / sigma
    c = np.sqrt(np.mean(Xw**2, axis=(0, 1)))
    Z = Xw / c
    Zf = Z.reshape(-1, r)
    s = np.linalg.svd(Zf, compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    if not s[-1] > RANK_TOL * s[0]:
        _, _, Vt = np.linalg.svd(Zf, full_matrices=False)
        v = Vt[-1]
        involved = [labels[k] for k in np.argsort(-np.abs(v)) if abs(v[k]) > 0.1]
        raise IdentificationError(
            f"logs do not determine {', '.join(involved)}: the stacked regressor is rank-deficient "
            f"(condition number {cond:.3g}); excite the joints these parameters act on")
    return _Scaled(Z, yw, c, sigma, cond)


def _nonnegative_bounds(model, params, base) -> np.ndarray:
    """Lower bound per base parameter: 0 for one that is a single parameter the model declares non-negative, else -inf."""
    nonnegative = set(model.nonnegative)
    return np.array([0.0 if params[k] in nonnegative and not (base.K.size and np.any(base.K[i])) else -np.inf
                     for i, k in enumerate(base.independent)])


def _solve(rows: _Scaled, method: str, forgetting: float, smoothed, lower: np.ndarray):
    """``(beta, weights, history, history_t, held)``: the scaled estimate, the row weights, the recursive history.

    The batch estimate keeps every parameter at or above ``lower`` (bounded
    least squares, only where the unbounded one breaks a bound); ``held``
    lists the indices held at their bound, with their unbounded values.
    """
    N, _, r = rows.Z.shape
    if method == "batch":
        Zf, zf = rows.Z.reshape(-1, r), rows.z.reshape(-1)
        beta = np.linalg.lstsq(Zf, zf, rcond=None)[0]
        held = {}
        if np.any(beta < lower):
            free = beta
            beta = optimize.lsq_linear(Zf, zf, bounds=(lower, np.full(r, np.inf)), method="bvls").x
            held = {k: float(free[k]) for k in range(r) if beta[k] <= lower[k] and free[k] < lower[k]}
        return beta, np.ones(N), None, None, held
    weights = forgetting ** np.arange(N - 1, -1, -1, dtype=float)
    rls = RecursiveLeastSquares(r, forgetting=forgetting, P0=1e6 / N)
    history = np.empty((N, r))
    for i in range(N):
        history[i] = rls.update(rows.Z[i], rows.z[i])
    return rls.theta.copy(), weights, history / rows.scale, np.concatenate([sm.t for sm in smoothed]), {}


def _covariance(rows: _Scaled, beta, weights, smoothed) -> np.ndarray:
    """Sandwich covariance of the scaled estimate, HAC within each log (module docstring, "Standard errors")."""
    Z = rows.Z
    N, n, r = Z.shape
    e = rows.z - Z @ beta  # (N, n)
    A = np.einsum("i,ijk,ijl->kl", weights, Z, Z)
    scores = weights[:, None] * np.einsum("ijk,ij->ik", Z, e)
    B = np.zeros((r, r))
    start = 0
    for sm in smoothed:
        stop = start + len(sm.t)
        B += _hac(scores[start:stop], sm.settings.lag)
        start = stop
    Ainv = np.linalg.inv(A)
    dof = N * n / max(N * n - r, 1)
    return Ainv @ B @ Ainv * dof


def _excitation(model, logs, smoothed, X, rows: _Scaled, cols: _Columns, base, estimate, std_error, model_value,
                labels):
    """``(excited, scale, warnings)``: which estimates the logs support (module docstring, "Excitation")."""
    zero_scale = _scales(model, cols.selected, base)
    scale = np.maximum.reduce([np.abs(estimate), np.abs(model_value), zero_scale])
    share = _noise_share(model, smoothed, X, rows.sigma, cols.estimated)
    precise = std_error <= EXCITATION_RATIO * scale
    clean = share <= NOISE_SHARE
    notes = []
    for k in range(len(estimate)):
        if not clean[k]:
            notes.append(f"{labels[k]} is not excited by these logs: position noise makes up {100 * share[k]:.0f} % "
                         f"of its regressor column, so its estimate {estimate[k]:.4g} (and its standard error) "
                         "mostly reflect the noise and the controller's reaction to it; add motion of the joints it acts on")
        elif not precise[k]:
            notes.append(f"{labels[k]} is not excited by these logs: its standard error {std_error[k]:.3g} is "
                         f"{100 * std_error[k] / scale[k]:.0f} % of its scale {scale[k]:.3g}; add motion of the joints it acts on")
    if rows.condition_number > COND_WARN:
        notes.append(f"condition number {rows.condition_number:.3g} > {COND_WARN:g}: the logs move some parameters' "
                     "columns together, so their estimates are sensitive to model errors")
    settings = smoothed[0].settings
    windows = sum(len(sm.t) for sm in smoothed) / settings.lag
    if windows < 10:
        notes.append(f"the logs span only {windows:.1f} lag windows of {settings.lag} samples; "
                     "the standard errors are rough (use longer logs)")
    return precise & clean, scale, notes


def identify(
    model,
    logs,
    params,
    *,
    method: str = "batch",
    cutoff: float | None = None,
    order: int = ORDER,
    forgetting: float = 1.0,
    log_names=None,
    warn: bool = True,
    derivatives=None,
) -> IdentificationResult:
    r"""Estimate the parameters ``params`` of ``model`` from logs (module docstring).

    Parameters
    ----------
    model : ArmModel
        A model with a regressor (``regressor``, ``param_names``, ``theta``):
        the PUMA models of 3.5.1 and 4.4.1, a URDF model. Parameters not in
        ``params`` are held at ``model.theta``.
    logs : Log, path or sequence of them
        Logs ``t,q1..qn,tau1..taun`` (:mod:`rovo.logs`); paths are read with
        :func:`rovo.logs.read_log` (a NaN is a :class:`~rovo.logs.LogError`).
    params : str or sequence of str
        Parameter names (``model.param_names``) or the keywords of
        :func:`resolve_params` (``"base"``, ``"payload"``, ``"all"``).
    method : {"batch", "recursive"}
        ``"batch"``: weighted least squares on all rows at once.
        ``"recursive"``: :class:`~rovo.identification.recursive.RecursiveLeastSquares`
        over the same rows in time order (log after log), with
        ``forgetting``; at ``forgetting = 1`` it ends at the batch estimate.
    cutoff : float, optional
        Low-pass cut-off (Hz); default chosen from the data (:func:`choose_cutoff`).
    order : int
        Butterworth order.
    forgetting : float
        Forgetting factor λ in (0, 1] of the recursive method; the standard
        errors then weight sample *i* of *N* by :math:`\lambda^{N-1-i}`.
    log_names : sequence of str, optional
        Names of the logs in messages (default their paths or "log k").
    warn : bool
        Also issue the result's warnings as :class:`IdentificationWarning`.
    derivatives : callable, optional
        ``derivatives(smoothed) -> smoothed``: replaces each filtered log's
        velocity and acceleration before the regressor is formed (the
        offline smoothers', :mod:`rovo.identification.offline_derivatives`);
        default the filter's own Savitzky–Golay derivatives.

    Returns
    -------
    IdentificationResult

    Raises
    ------
    IdentificationError
        Unknown parameters, a too-short log, a bad cut-off, or data that do
        not determine the parameters at all (rank-deficient regressor).
    LogError
        For a log file that cannot be read (missing, NaN, non-increasing time).
    """
    _check_method(method, forgetting)
    params = resolve_params(model, params)
    logs, labels = _as_logs(model, logs, log_names)
    theta = np.asarray(model.theta, dtype=float)
    if theta.ndim != 1:
        raise IdentificationError("model: a batched-parameter model cannot be identified; use one parameter set")
    base, info = _base_of(model, params)
    cols = _columns(model, params, base)
    model_value = base.values(theta[cols.selected])
    labels_b = tuple(base.labels()) if not base.full_rank else tuple(params[k] for k in base.independent)
    smoothed, notes, processing = _smooth_logs(logs, labels, cutoff, order)
    info += processing
    if derivatives is not None:
        smoothed = derivatives(smoothed)

    blocks = [_rows(model, sm, cols.estimated, cols.held, theta) for sm in smoothed]
    X = np.concatenate([b[0] for b in blocks])  # (N, n, r)
    y = np.concatenate([b[1] for b in blocks])  # (N, n)
    rows = _scaled_rows(X, y, _reference_rms(model, cols.selected, base), labels_b)
    beta, weights, history, history_t, held = _solve(rows, method, forgetting, smoothed,
                                                     _nonnegative_bounds(model, params, base))
    estimate = beta / rows.scale
    for k, free in held.items():
        info.append(f"{labels_b[k]} held at 0, the least value a physical arm allows (unbounded least squares gave "
                    f"{free / rows.scale[k]:.4g})")
    cov = _covariance(rows, beta, weights, smoothed)
    std_error = np.sqrt(np.maximum(np.diag(cov), 0.0)) / rows.scale
    excited, scale, more = _excitation(model, logs, smoothed, X, rows, cols, base, estimate, std_error, model_value,
                                       labels_b)
    notes += more
    fits = [Fit(sm.name, sm.t, sm.tau, known + Xk @ estimate) for sm, (Xk, _, known) in zip(smoothed, blocks)]
    result = IdentificationResult(
        model=model.name, params=params, names=labels_b, estimate=estimate, std_error=std_error,
        model_value=model_value, excited=excited, scale=scale, condition_number=rows.condition_number, base=base,
        warnings=notes, settings=smoothed[0].settings, method=method, forgetting=float(forgetting), fits=fits,
        joint_sigma=rows.sigma, rows=len(X), notes=info, history=history, history_t=history_t,
        held=tuple(model.param_names[k] for k in cols.held), covariance=cov / np.outer(rows.scale, rows.scale),
        _model=model,
    )
    if warn:
        for note in notes:
            warnings.warn(note, IdentificationWarning, stacklevel=2)
    return result


def predict(result: IdentificationResult, logs, *, log_names=None) -> list[Fit]:
    """Measured (filtered) and predicted torque on other logs, with the identification's filter.

    The prediction is :math:`Y_e\\hat\\theta_e + Y_h\\theta_h` on the
    filtered signals of each log (the cut-off of ``result``), so held-out
    logs are compared exactly as the identification logs were.
    """
    model = result._model
    logs, labels = _as_logs(model, logs, log_names)
    theta = np.asarray(model.theta, dtype=float)
    cols = _columns(model, result.params, result.base)
    fits = []
    for log, lab in zip(logs, labels):
        with _as_identification_error():
            pieces, _ = smooth_segments(log, result.settings.cutoff, order=result.settings.order, name=lab,
                                        reason=result.settings.reason)
        for sm in pieces:
            Xk, _, known = _rows(model, sm, cols.estimated, cols.held, theta)
            fits.append(Fit(sm.name, sm.t, sm.tau, known + Xk @ result.estimate))
    return fits
