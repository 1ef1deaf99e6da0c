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
of long logs. On simulated PUMA logs (``tests/test_identification.py``) the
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
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import interpolate, signal

from ..logs import Log, read_log
from .base_parameters import BaseParameters, base_parameters, random_states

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

ORDER = 4  # Butterworth order (zero-phase: the magnitude is squared)
SG_WINDOW, SG_ORDER = 7, 4  # Savitzky-Golay derivative
EDGE_ENERGY = 1e-8  # impulse-response tail energy left at the trimmed edge
SNR_EDGE = 1e3  # 30 dB above the noise floor marks the excitation band edge
EXCITATION_RATIO = 0.1  # se above 10 % of a parameter's scale: not excited
TORQUE_SHARE = 0.01  # the zero-value scale: 1 % of the torque on random states
COND_WARN = 1e3
DEAD_COLUMN = 1e-9  # a column this small against random states is numerically zero
NOISE_SHARE = 0.1  # noise above 10 % of a regressor column: not excited
LAG_FACTOR = 2  # lag window of the standard errors, in filter edges
RANK_TOL = 1e-10


class IdentificationError(ValueError):
    """The logs or the arguments cannot give an estimate; the message names the cause."""


class IdentificationWarning(UserWarning):
    """An estimate was computed but the data do not support it well (poor excitation, short logs)."""


# ----------------------------------------------------------------------------- signals


@dataclass(frozen=True)
class FilterSettings:
    """The zero-phase filter of one identification (module docstring).

    Attributes
    ----------
    cutoff : float
        Butterworth cut-off (Hz).
    order : int
        Butterworth order (the zero-phase filter squares its magnitude).
    fs : float
        Sampling rate (Hz) of the (resampled) log.
    edge : int
        Samples dropped at each end of a log (the filter's transient).
    lag : int
        Lag window M of the standard errors (samples).
    reason : str
        How the cut-off was chosen.
    """

    cutoff: float
    order: int
    fs: float
    edge: int
    lag: int
    reason: str

    def to_json(self) -> dict:
        return {"filter": f"Butterworth order {self.order}, zero-phase (sosfiltfilt)", "cutoff_hz": self.cutoff,
                "fs_hz": self.fs, "edge_samples": self.edge, "lag_samples": self.lag, "reason": self.reason}


@dataclass(frozen=True)
class Smoothed:
    """Filtered signals of one log, with the transient edges dropped.

    ``t`` (N,), ``q``, ``v``, ``a``, ``tau`` (N, n): time, position,
    velocity, acceleration and the filtered, ZOH-centred torque at each
    retained sample. ``full`` holds ``(q, v, a)`` over the whole log, from
    which the regressor is computed before it is filtered (and trimmed).
    """

    name: str
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    settings: FilterSettings
    resampled: bool
    sos: np.ndarray = field(repr=False, default=None)
    full: tuple = field(repr=False, default=())
    keep: slice = field(repr=False, default=None)

    def filtered_regressor(self, model) -> np.ndarray:
        r""":math:`L[Y(\bar q, \dot{\bar q}, \ddot{\bar q})]` at the retained samples, ``(N, n, p)``."""
        Y = model.regressor(*self.full)
        return signal.sosfiltfilt(self.sos, Y, axis=0)[self.keep]


def _uniform(log: Log, name: str):
    """``(t, q, tau_box, dt, resampled)``: the log on a uniform grid and the box-averaged torque."""
    t, q, tau = log.t, log.q, log.tau
    if len(t) < 3:
        raise IdentificationError(f"{name}: has {len(t)} rows; identification needs far more (see the filter's edge)")
    dts = np.diff(t)
    dt = float(np.median(dts))
    resampled = bool(np.max(np.abs(dts - dt)) > 1e-3 * dt)
    # integral of the staircase (tau[i] on [t_i, t_{i+1}), the last row held one more period)
    knots = np.concatenate([[t[0] - dt], t, [t[-1] + dt]])
    steps = np.concatenate([tau[:1], tau, tau[-1:]])
    integral = np.concatenate([np.zeros((1, tau.shape[1])), np.cumsum(steps[:-1] * np.diff(knots)[:, None], axis=0)])
    if resampled:
        grid = t[0] + dt * np.arange(int(np.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)
        q = interpolate.CubicSpline(t, q, axis=0)(grid)
        t = grid
    box = np.stack([np.interp(t + dt / 2, knots, integral[:, j]) - np.interp(t - dt / 2, knots, integral[:, j])
                    for j in range(tau.shape[1])], -1) / dt
    return t, q, box, dt, resampled


def _edge(sos) -> int:
    """Samples after which the filter's impulse response keeps less than ``EDGE_ENERGY`` of its energy."""
    length = 256
    while True:
        x = np.zeros(length)
        x[0] = 1.0
        h = signal.sosfilt(sos, x)
        tail = np.cumsum((h**2)[::-1])[::-1] / np.sum(h**2)
        if tail[-1] < EDGE_ENERGY * 1e-2 or length > 1 << 22:
            return int(np.argmax(tail < EDGE_ENERGY))
        length *= 4


def noise_level(q: np.ndarray, fs: float) -> np.ndarray:
    """Per-joint white-noise σ of positions ``q`` (N, n) from the spectrum's floor above fs/4 (rad)."""
    return _spectrum(q, fs)[2]


def _band_edge(q: np.ndarray, fs: float) -> tuple[float, float]:
    """Highest frequency (Hz) where a joint's position spectrum is ``SNR_EDGE`` above its white noise floor, and the bin width."""
    edge, df, _ = _spectrum(q, fs)
    return edge, df


def _spectrum(q: np.ndarray, fs: float):
    N = q.shape[0]
    nper = int(min(N, 2 ** int(np.floor(np.log2(max(N // 4, 16))))))
    f, P = signal.welch(q, fs=fs, window="blackmanharris", nperseg=nper, detrend="linear", axis=0)
    top = f >= fs / 4
    edges, sigma = [], []
    for j in range(q.shape[1]):
        floor = float(np.median(P[top, j])) if np.any(top) else 0.0
        above = np.nonzero(P[:, j] > SNR_EDGE * max(floor, 1e-300))[0]
        edges.append(float(f[above[-1]]) if above.size else 0.0)
        sigma.append(np.sqrt(floor * fs / 2))  # one-sided PSD of white noise: sigma^2 / (fs / 2)
    return max(edges), float(f[1] - f[0]), np.array(sigma)


def choose_cutoff(logs, names=None) -> tuple[float, str, bool]:
    """The default cut-off (Hz) for ``logs``, the reason, and whether any motion was found above the noise.

    As in the module docstring; when no joint of any log moves above its noise
    floor (a log at rest), the cut-off is 5 Hz (at most 0.2 fs) and the third
    value is False.
    """
    edge, rates, resolution = 0.0, [], 0.0
    for k, log in enumerate(logs):
        _, q, _, dt, _ = _uniform(log, f"log {k + 1}" if names is None else names[k])
        rates.append(1.0 / dt)
        e, df = _band_edge(q, 1.0 / dt)
        edge, resolution = max(edge, e), max(resolution, df)
    fs = min(rates)
    if edge <= 2 * resolution:
        fc = min(5.0, 0.2 * fs)
        return fc, f"no motion above the position-noise floor was found; default {fc:g} Hz", False
    fc = float(np.clip(2.0 * edge, 1.0, 0.2 * fs))
    reason = (f"2 x the excitation band edge {edge:.3g} Hz (highest frequency 30 dB above the position-noise floor), "
              f"within [1 Hz, 0.2 fs]")
    return fc, reason, True


def smooth(log: Log, cutoff: float, *, order: int = ORDER, name: str = "log", reason: str = "given") -> Smoothed:
    """Zero-phase filtered positions, derivatives and torque of one log (module docstring).

    Raises
    ------
    IdentificationError
        If ``cutoff`` is not in (0, fs/2) or the log is too short for the filter.
    """
    t, q, tau_box, dt, resampled = _uniform(log, name)
    fs = float(f"{1.0 / dt:.12g}")
    if not (np.isfinite(cutoff) and 0 < cutoff < 0.5 * fs):
        raise IdentificationError(f"cutoff must be in (0, fs/2) = (0, {0.5 * fs:.6g}) Hz for {name}, got {cutoff!r}")
    sos = signal.butter(order, cutoff, fs=fs, output="sos")
    edge = max(_edge(sos), SG_WINDOW)
    settings = FilterSettings(float(cutoff), int(order), fs, edge, LAG_FACTOR * edge, reason)
    N = len(t)
    need = 2 * edge + 2 * settings.lag + 1
    if N < need:
        raise IdentificationError(
            f"{name}: too short: {N} rows ({N * dt:.3g} s); at {fs:.4g} Hz with a {cutoff:.3g} Hz cut-off identification "
            f"needs at least {need} rows ({need * dt:.3g} s): the filter's transient of {edge} rows is dropped at each end "
            f"and the standard errors need at least two lag windows of {settings.lag} rows"
        )
    q_f = signal.sosfiltfilt(sos, q, axis=0)
    v = signal.savgol_filter(q_f, SG_WINDOW, SG_ORDER, deriv=1, delta=dt, axis=0)
    a = signal.savgol_filter(q_f, SG_WINDOW, SG_ORDER, deriv=2, delta=dt, axis=0)
    tau_f = signal.sosfiltfilt(sos, tau_box, axis=0)
    keep = slice(edge, N - edge)
    return Smoothed(name, t[keep], q_f[keep], v[keep], a[keep], tau_f[keep], settings, resampled, sos, (q_f, v, a), keep)


# ----------------------------------------------------------------------------- parameters


def _param_groups(model) -> dict[str, list[str]]:
    names = list(model.param_names)
    groups = {"all": names}
    if any(n.startswith("payload.") for n in names):  # a URDF model
        dyn = [n for n in names if not n.startswith("payload.") and not n.endswith((".coulomb", ".armature"))]
        groups["base"] = dyn
        groups["payload"] = [n for n in names if n.startswith("payload.")]
    else:
        groups["base"] = names
    return groups


def resolve_params(model, params) -> tuple[str, ...]:
    """Names of the parameters to estimate from ``params`` (names, comma-separated text or group keywords).

    Keywords: ``all`` (every parameter), ``base`` (for a URDF model the ten
    inertial parameters of every link plus viscous friction, otherwise every
    parameter), ``payload`` (a URDF model's payload parameters).

    Raises
    ------
    IdentificationError
        For an unknown or repeated name; the message lists the model's parameters.
    """
    if not hasattr(model, "regressor") or not hasattr(model, "param_names"):
        raise IdentificationError(f"model {getattr(model, 'name', model)!r} has no regressor (Property 5) to identify with")
    if isinstance(params, str):
        params = [p.strip() for p in params.split(",") if p.strip()]
    params = list(params or [])
    if not params:
        raise IdentificationError(f"params: give at least one parameter of {model.name!r}: {', '.join(model.param_names)}")
    groups = _param_groups(model)
    out: list[str] = []
    names = tuple(model.param_names)
    for p in params:
        chosen = groups.get(p, [p])
        for c in chosen:
            if c not in names:
                keys = ", ".join(sorted(groups))
                raise IdentificationError(
                    f"params: unknown parameter {c!r} of {model.name!r}; its parameters are {', '.join(names)} "
                    f"(or the groups {keys})")
            if c in out:
                raise IdentificationError(f"params: {c!r} is given twice")
            out.append(c)
    return tuple(out)


# ----------------------------------------------------------------------------- results


@dataclass
class Fit:
    """Measured (filtered) and predicted torque of one log, ``(N, n)`` each, at times ``t``."""

    name: str
    t: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray

    @property
    def rms_error(self) -> np.ndarray:
        """RMS of measured − predicted per joint (N·m)."""
        return np.sqrt(np.mean((self.measured - self.predicted) ** 2, axis=0))

    @property
    def relative_rms_error(self) -> np.ndarray:
        """Per joint: RMS error / RMS measured torque."""
        return self.rms_error / np.sqrt(np.mean(self.measured**2, axis=0))

    @property
    def total_relative_rms_error(self) -> float:
        """‖measured − predicted‖ / ‖measured‖ over every joint and sample."""
        return float(np.linalg.norm(self.measured - self.predicted) / np.linalg.norm(self.measured))


@dataclass
class IdentificationResult:
    """Estimates, standard errors and diagnostics of one identification.

    Attributes
    ----------
    model : str
        The model's name.
    params : tuple of str
        The parameters asked for (model names).
    names : tuple of str
        The quantities estimated: ``params`` themselves, or their base
        combinations (labels like ``"a1 + 0.37*a9"``) where the parameters
        are not identifiable one by one.
    estimate, std_error : ndarray, shape (r,)
        Estimates and their standard errors (units of the parameters).
    model_value : ndarray, shape (r,)
        The model's value of each estimated quantity.
    excited : ndarray of bool, shape (r,)
        False where the data do not excite the quantity (module docstring).
    condition_number : float
        :math:`\\kappa` of the weighted, column-scaled stacked regressor.
    base : BaseParameters
        The base-parameter analysis of ``params``.
    warnings : list of str
        What limits the estimates: parameters the data do not excite, a
        large condition number, short logs, a log at rest.
    settings : FilterSettings
        The filter (cut-off, edge, lag window).
    method : str
        ``"batch"`` or ``"recursive"``.
    forgetting : float
        Forgetting factor of the recursive method (1 for batch).
    fits : list of Fit
        Measured and predicted torque of each log.
    joint_sigma : ndarray, shape (n,)
        Residual standard deviation per joint (N·m) of the first pass (the weights).
    rows : int
        Samples used (after dropping edges), over all logs.
    notes : list of str
        Facts about the parameterisation and the processing: base
        combinations, parameters without effect, resampling.
    history : ndarray, shape (rows, r), optional
        The recursive estimate after each sample.
    """

    model: str
    params: tuple[str, ...]
    names: tuple[str, ...]
    estimate: np.ndarray
    std_error: np.ndarray
    model_value: np.ndarray
    excited: np.ndarray
    scale: np.ndarray
    condition_number: float
    base: BaseParameters
    warnings: list[str]
    settings: FilterSettings
    method: str
    forgetting: float
    fits: list[Fit]
    joint_sigma: np.ndarray
    rows: int
    notes: list[str] = field(default_factory=list)
    history: np.ndarray | None = None
    history_t: np.ndarray | None = None
    held: tuple[str, ...] = ()
    _model: object = field(default=None, repr=False, compare=False)

    def to_json(self) -> dict:
        """The result as JSON-friendly data (no arrays of samples)."""
        fit_err = [f.relative_rms_error.tolist() for f in self.fits]
        return {
            "model": self.model,
            "method": self.method,
            "forgetting": self.forgetting,
            "params": list(self.params),
            "estimates": [
                {"name": n, "estimate": float(e), "std_error": float(s), "model_value": float(m), "excited": bool(x)}
                for n, e, s, m, x in zip(self.names, self.estimate, self.std_error, self.model_value, self.excited)
            ],
            "condition_number": self.condition_number,
            "base_parameters": None if self.base.full_rank else self.base.combinations(),
            "no_effect": [self.base.names[k] for k in self.base.no_effect],
            "filter": self.settings.to_json(),
            "rows": self.rows,
            "joint_sigma_nm": self.joint_sigma.tolist(),
            "relative_rms_error": {f.name: e for f, e in zip(self.fits, fit_err)},
            "warnings": list(self.warnings),
            "notes": list(self.notes),
        }

    def theta(self) -> np.ndarray:
        """The model's full ``theta`` with the estimates put in (only when every parameter is identifiable alone).

        Raises
        ------
        IdentificationError
            If the estimates are base combinations (no unique full ``theta``).
        """
        if not self.base.full_rank:
            raise IdentificationError("the estimates are base combinations, which do not fix every parameter; "
                                      "use predict() for torques")
        theta = np.array(self._model.theta, dtype=float)
        names = list(self._model.param_names)
        for n, e in zip(self.names, self.estimate):
            theta[names.index(n)] = e
        return theta


# ----------------------------------------------------------------------------- least squares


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


def _hac(S: np.ndarray, M: int) -> np.ndarray:
    r"""Bartlett-weighted long-run covariance :math:`\sum_{|l|\le M}(1 - |l|/(M+1))\sum_i s_i s_{i+l}^T`.

    Computed as :math:`\frac{1}{M+1}\sum_t b_t b_t^T` with :math:`b_t` the sums of
    :math:`M+1` consecutive scores (zero-padded), which is the same number.
    """
    p = S.shape[1]
    padded = np.concatenate([np.zeros((M, p)), S, np.zeros((M, p))])
    c = np.concatenate([np.zeros((1, p)), np.cumsum(padded, axis=0)])
    b = c[M + 1:] - c[:-(M + 1)]
    return b.T @ b / (M + 1)


def _rows(model, sm: Smoothed, est_cols, held_cols, theta):
    Y = sm.filtered_regressor(model)  # (N, n, p)
    known = Y[..., held_cols] @ theta[held_cols] if held_cols else np.zeros(sm.tau.shape)
    return Y[..., est_cols], sm.tau - known, known


def _reference_rms(model, cols_all, base: BaseParameters) -> np.ndarray:
    """RMS of each base column on the random states of the base-parameter analysis."""
    q, v, a = random_states(model, 100, seed=7)
    Yb = base.columns(model.regressor(q, v, a)[..., cols_all])
    return np.sqrt(np.mean(Yb**2, axis=(0, 1)))


def _scales(model, cols_all, base: BaseParameters) -> np.ndarray:
    """The zero-value scale of each base parameter: 1 % of the torque on random states over its column's RMS."""
    q, v, a = random_states(model, 100, seed=7)
    Y = model.regressor(q, v, a)
    tau = Y @ np.asarray(model.theta, dtype=float)
    Yb = base.columns(Y[..., cols_all])
    rms_tau = np.sqrt(np.mean(tau**2))
    rms_col = np.sqrt(np.mean(Yb**2, axis=(0, 1)))
    share = np.where(rms_col > 0, TORQUE_SHARE * rms_tau / np.where(rms_col > 0, rms_col, 1.0), np.inf)
    return share


def _noise_share(model, logs, smoothed, X, sigma, est_cols) -> np.ndarray:
    r"""Share of each estimated regressor column that the position noise alone would change.

    A parametric bootstrap of the regressor's noise: noise of the level
    measured in each log (:func:`noise_level`) is added to its positions once
    more, the filtered regressor is recomputed, and the change is compared
    with the column: :math:`\rho_k = \|X'_k - X_k\| / \|X_k\|` over the
    weighted rows. Where :math:`\rho_k` is not small the column is made of
    noise (a log at rest), and least squares is biased by the noise's
    correlation with the closed loop's torque.
    """
    rng = np.random.default_rng(20240917)
    dX, start = [], 0
    for log, sm in zip(logs, smoothed):
        _, q, _, dt, _ = _uniform(log, sm.name)
        sig = noise_level(q, 1.0 / dt)
        noisy = Log(log.t, log.q + sig * rng.standard_normal(log.q.shape), log.tau)
        sm2 = smooth(noisy, sm.settings.cutoff, order=sm.settings.order, name=sm.name, reason=sm.settings.reason)
        stop = start + len(sm.t)
        dX.append(sm2.filtered_regressor(model)[..., est_cols] - X[start:stop])
        start = stop
    dX = np.concatenate(dX) / sigma[:, None]
    Xw = X / sigma[:, None]
    norm = np.sqrt(np.sum(Xw**2, axis=(0, 1)))
    return np.sqrt(np.sum(dX**2, axis=(0, 1))) / np.where(norm > 0, norm, 1.0)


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
    if method not in ("batch", "recursive"):
        raise IdentificationError(f"method must be 'batch' or 'recursive', got {method!r}")
    if not (isinstance(forgetting, (int, float)) and 0 < forgetting <= 1):
        raise IdentificationError(f"forgetting must be in (0, 1], got {forgetting!r}")
    if method == "batch" and forgetting != 1:
        raise IdentificationError("forgetting applies to method='recursive' only")
    params = resolve_params(model, params)
    logs, labels = _as_logs(model, logs, log_names)
    names_all = list(model.param_names)
    theta = np.asarray(model.theta, dtype=float)
    if theta.ndim != 1:
        raise IdentificationError("model: a batched-parameter model cannot be identified; use one parameter set")
    base = base_parameters(model, params)
    if base.rank == 0:
        raise IdentificationError(f"params: none of {list(params)} changes the torque of {model.name!r}")
    sel = [names_all.index(p) for p in params]
    est_cols = [sel[k] for k in base.independent]
    held = [k for k in range(len(names_all)) if k not in sel]
    notes: list[str] = []  # warnings: the data do not support the estimate well
    info: list[str] = []  # notes: facts about the parameterisation and the processing
    if not base.full_rank:
        dep = [params[k] for k in base.dependent if k not in base.no_effect]
        if dep:
            info.append(f"{len(params)} parameters have {base.rank} identifiable combinations (base parameters): "
                         f"{', '.join(dep)} enter only through others")
        if base.no_effect:
            info.append(f"{', '.join(params[k] for k in base.no_effect)} never change the torque and are not estimated")
    theta_sel_model = theta[sel]
    model_value = base.values(theta_sel_model)
    labels_b = tuple(base.labels()) if not base.full_rank else tuple(params[k] for k in base.independent)

    if cutoff is None:
        cutoff, reason, moving = choose_cutoff(logs, labels)
        if not moving:
            notes.append("the positions show no motion above their noise floor (a log at rest?): "
                         "nothing but gravity can be identified from it")
    else:
        reason = "given"
        cutoff = float(cutoff)
    smoothed = [smooth(log, cutoff, order=order, name=lab, reason=reason) for log, lab in zip(logs, labels)]
    settings = smoothed[0].settings
    if any(s.resampled for s in smoothed):
        info.append("resampled to a uniform period: " + ", ".join(s.name for s in smoothed if s.resampled))
    rates = {round(s.settings.fs, 6) for s in smoothed}
    if len(rates) > 1:
        info.append(f"logs have different rates {sorted(rates)} Hz; each is filtered at its own")

    blocks = [_rows(model, sm, est_cols, held, theta) for sm in smoothed]
    X = np.concatenate([b[0] for b in blocks])  # (N, n, r)
    y = np.concatenate([b[1] for b in blocks])  # (N, n)
    N, n, r = X.shape
    if N * n <= r:
        raise IdentificationError(f"logs: {N * n} torque rows cannot determine {r} parameters")
    # pass 1: ordinary least squares for the per-joint residual level
    colrms = np.sqrt(np.mean(X**2, axis=(0, 1)))
    ref_rms = _reference_rms(model, sel, base)
    dead = [labels_b[k] for k in range(r) if not colrms[k] > DEAD_COLUMN * ref_rms[k]]
    if dead:
        raise IdentificationError(f"logs do not excite {', '.join(dead)} at all (their regressor columns are zero): "
                                 "the joints they act on do not move")
    beta0 = np.linalg.lstsq((X / colrms).reshape(-1, r), y.reshape(-1), rcond=None)[0]
    e0 = y - (X / colrms) @ beta0
    sigma = np.sqrt(np.mean(e0**2, axis=0))
    floor = max(float(np.max(sigma)) * 1e-6, 1e-12)
    sigma = np.maximum(sigma, floor)
    # pass 2: weighted, column-scaled
    Xw, yw = X / sigma[:, None], y / sigma
    c = np.sqrt(np.mean(Xw**2, axis=(0, 1)))
    Z = Xw / c
    Zf = Z.reshape(-1, r)
    s = np.linalg.svd(Zf, compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    if not s[-1] > RANK_TOL * s[0]:
        _, _, Vt = np.linalg.svd(Zf, full_matrices=False)
        v = Vt[-1]
        involved = [labels_b[k] for k in np.argsort(-np.abs(v)) if abs(v[k]) > 0.1]
        raise IdentificationError(
            f"logs do not determine {', '.join(involved)}: the stacked regressor is rank-deficient "
            f"(condition number {cond:.3g}); excite the joints these parameters act on")
    weights = np.ones(N)
    history = history_t = None
    if method == "batch":
        beta = np.linalg.lstsq(Zf, yw.reshape(-1), rcond=None)[0]
    else:
        from .recursive import RecursiveLeastSquares

        weights = forgetting ** np.arange(N - 1, -1, -1, dtype=float)
        rls = RecursiveLeastSquares(r, forgetting=forgetting, P0=1e6 / N)
        history = np.empty((N, r))
        for i in range(N):
            history[i] = rls.update(Z[i], yw[i])
        beta = rls.theta.copy()
        history = history / c
        history_t = np.concatenate([sm.t for sm in smoothed])
    e = yw - Z @ beta  # (N, n)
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
    cov = Ainv @ B @ Ainv * dof
    estimate = beta / c
    std_error = np.sqrt(np.maximum(np.diag(cov), 0.0)) / c

    # diagnostics
    zero_scale = _scales(model, sel, base)
    scale = np.maximum.reduce([np.abs(estimate), np.abs(model_value), zero_scale])
    share = _noise_share(model, logs, smoothed, X, sigma, est_cols)
    precise = std_error <= EXCITATION_RATIO * scale
    clean = share <= NOISE_SHARE
    excited = precise & clean
    for k in range(r):
        if not clean[k]:
            notes.append(f"{labels_b[k]} is not excited by these logs: position noise makes up {100 * share[k]:.0f} % "
                         f"of its regressor column, so its estimate {estimate[k]:.4g} (and its standard error) "
                         "mostly reflect the noise and the controller's reaction to it; add motion of the joints it acts on")
        elif not precise[k]:
            notes.append(f"{labels_b[k]} is not excited by these logs: its standard error {std_error[k]:.3g} is "
                         f"{100 * std_error[k] / scale[k]:.0f} % of its scale {scale[k]:.3g}; add motion of the joints it acts on")
    if cond > COND_WARN:
        notes.append(f"condition number {cond:.3g} > {COND_WARN:g}: the logs move some parameters' columns together, "
                     "so their estimates are sensitive to model errors")
    windows = sum(len(sm.t) for sm in smoothed) / settings.lag
    if windows < 10:
        notes.append(f"the logs span only {windows:.1f} lag windows of {settings.lag} samples; "
                     "the standard errors are rough (use longer logs)")
    fits = []
    for sm, (Xk, yk, known) in zip(smoothed, blocks):
        fits.append(Fit(sm.name, sm.t, sm.tau, known + Xk @ estimate))
    result = IdentificationResult(
        model=model.name, params=params, names=labels_b, estimate=estimate, std_error=std_error,
        model_value=model_value, excited=excited, scale=scale, condition_number=cond, base=base, warnings=notes,
        settings=settings, method=method, forgetting=float(forgetting), fits=fits, joint_sigma=sigma, rows=N,
        notes=info, history=history, history_t=history_t, held=tuple(names_all[k] for k in held), _model=model,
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
    names_all = list(model.param_names)
    theta = np.asarray(model.theta, dtype=float)
    sel = [names_all.index(p) for p in result.params]
    est_cols = [sel[k] for k in result.base.independent]
    held = [k for k in range(len(names_all)) if k not in sel]
    fits = []
    for log, lab in zip(logs, labels):
        sm = smooth(log, result.settings.cutoff, order=result.settings.order, name=lab, reason=result.settings.reason)
        Xk, _, known = _rows(model, sm, est_cols, held, theta)
        fits.append(Fit(lab, sm.t, sm.tau, known + Xk @ result.estimate))
    return fits
