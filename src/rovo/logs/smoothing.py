r"""Zero-phase filtering of a log for identification: cut-off choice, filtered positions, derivatives and torque.

The method (Butterworth low-pass run forwards and backwards, Savitzky–Golay
derivatives, zero-order-hold centred torque, cut-off from the position
spectrum, dropped transient edges) is described in
:mod:`rovo.identification.batch`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import interpolate, signal

from rovo.logs.log import Log

class SmoothingError(ValueError):
    """A log cannot be filtered as asked: too short for the filter, or a cut-off outside (0, fs/2)."""


ORDER = 4  # Butterworth order (zero-phase: the magnitude is squared)
#: Longest interval, in nominal periods, that the resampling bridges; a longer gap (a sample missing for more than
#: two periods) splits a log into segments filtered apart: a spline across it would invent the motion, and the
#: grid of a long gap would be as long as the gap.
BRIDGED_PERIODS = 3.5
SG_WINDOW, SG_ORDER = 7, 4  # Savitzky-Golay derivative
EDGE_ENERGY = 1e-8  # impulse-response tail energy left at the trimmed edge
SNR_EDGE = 1e3  # 30 dB above the noise floor marks the excitation band edge
LAG_FACTOR = 2  # lag window of the standard errors, in filter edges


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
    log: Log = field(repr=False, default=None)  # the log (or segment) it was made from

    def filtered_regressor(self, model) -> np.ndarray:
        r""":math:`L[Y(\bar q, \dot{\bar q}, \ddot{\bar q})]` at the retained samples, ``(N, n, p)``."""
        Y = model.regressor(*self.full)
        return signal.sosfiltfilt(self.sos, Y, axis=0)[self.keep]


def _uniform(log: Log, name: str):
    """``(t, q, tau_box, dt, resampled)``: the log on a uniform grid and the box-averaged torque."""
    t, q, tau = log.t, log.q, log.tau
    if len(t) < 3:
        raise SmoothingError(f"{name}: has {len(t)} rows; the filter needs far more (see its edge's edge)")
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


@dataclass(frozen=True)
class Segments:
    """A log split at its gaps (:data:`BRIDGED_PERIODS`): the pieces, named by their rows, and what was split.

    Attributes
    ----------
    pieces : list of (Log, str)
        Each segment and its name (``"NAME rows a-b"``, data rows from 1; the log's own name if unsplit).
    gaps : list of (int, float)
        Each gap split at: the row after it (from 1) and its length (s).
    """

    pieces: list
    gaps: list

    def note(self, name: str) -> str | None:
        """One line on the split, or ``None`` if the log has no gap."""
        if not self.gaps:
            return None
        longest = max(self.gaps, key=lambda g: g[1])
        return (f"{name}: split at {len(self.gaps)} gap{'s' if len(self.gaps) > 1 else ''} longer than "
                f"{BRIDGED_PERIODS:g} periods (the longest {longest[1]:.4g} s, before row {longest[0]}): each of its "
                f"{len(self.pieces)} segments is filtered on its own")


def split_at_gaps(log: Log, name: str = "log") -> Segments:
    """``log`` in segments between its gaps longer than :data:`BRIDGED_PERIODS` nominal (median) periods."""
    dts = np.diff(log.t)
    if dts.size == 0:
        return Segments([(log, name)], [])
    cuts = np.nonzero(dts > BRIDGED_PERIODS * float(np.median(dts)))[0] + 1
    if cuts.size == 0:
        return Segments([(log, name)], [])
    bounds = [0, *cuts.tolist(), len(log)]
    pieces = [(Log(log.t[a:b], log.q[a:b], log.tau[a:b]), f"{name} rows {a + 1}-{b}") for a, b in zip(bounds, bounds[1:])]
    return Segments(pieces, [(int(c) + 1, float(dts[c - 1])) for c in cuts])


def smooth_segments(log: Log, cutoff: float, *, order: int = ORDER, name: str = "log", reason: str = "given",
                    errors: bool = True) -> tuple[list[Smoothed], list[str]]:
    """:func:`smooth` on every segment of ``log`` between its gaps; ``(smoothed, notes)``.

    Segments too short for the filter are left out, and the notes say how many
    rows that costs; if none is long enough, the longest one's error is raised.
    """
    segments = split_at_gaps(log, name)
    smoothed, short, refused = [], 0, []
    for piece, label in segments.pieces:
        try:
            smoothed.append(smooth(piece, cutoff, order=order, name=label, reason=reason, errors=errors))
        except SmoothingError as exc:
            short += len(piece)
            refused.append((len(piece), exc))
    if not smoothed:
        raise max(refused, key=lambda e: e[0])[1]
    notes = [n for n in [segments.note(name)] if n]
    if short:
        notes.append(f"{name}: {short} rows in {len(refused)} segment{'s' if len(refused) > 1 else ''} too short for the "
                     "filter are left out")
    return smoothed, notes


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
        pieces = split_at_gaps(log, f"log {k + 1}" if names is None else names[k]).pieces
        longest, label = max(pieces, key=lambda p: len(p[0]))
        _, q, _, dt, _ = _uniform(longest, label)  # the spectrum of the longest segment between gaps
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


def smooth(log: Log, cutoff: float, *, order: int = ORDER, name: str = "log", reason: str = "given",
           errors: bool = True) -> Smoothed:
    """Zero-phase filtered positions, derivatives and torque of one log (module docstring).

    ``errors``: the rows will serve standard errors too, which need two lag
    windows beside the filter's transients (identification); a torque
    residual needs only the transients dropped.

    Raises
    ------
    SmoothingError
        If ``cutoff`` is not in (0, fs/2) or the log is too short for the filter.
    """
    t, q, tau_box, dt, resampled = _uniform(log, name)
    fs = float(f"{1.0 / dt:.12g}")
    if not (np.isfinite(cutoff) and 0 < cutoff < 0.5 * fs):
        raise SmoothingError(f"cutoff must be in (0, fs/2) = (0, {0.5 * fs:.6g}) Hz for {name}, got {cutoff!r}")
    sos = signal.butter(order, cutoff, fs=fs, output="sos")
    edge = max(_edge(sos), SG_WINDOW)
    settings = FilterSettings(float(cutoff), int(order), fs, edge, LAG_FACTOR * edge, reason)
    N = len(t)
    need = 2 * edge + (2 * settings.lag if errors else 0) + 1
    if N < need:
        raise SmoothingError(
            f"{name}: too short: {N} rows ({N * dt:.3g} s); at {fs:.4g} Hz with a {cutoff:.3g} Hz cut-off the filter "
            f"needs at least {need} rows ({need * dt:.3g} s): its transient of {edge} rows is dropped at each end"
            + (f" and the standard errors need at least two lag windows of {settings.lag} rows" if errors else "")
        )
    q_f = signal.sosfiltfilt(sos, q, axis=0)
    v = signal.savgol_filter(q_f, SG_WINDOW, SG_ORDER, deriv=1, delta=dt, axis=0)
    a = signal.savgol_filter(q_f, SG_WINDOW, SG_ORDER, deriv=2, delta=dt, axis=0)
    tau_f = signal.sosfiltfilt(sos, tau_box, axis=0)
    keep = slice(edge, N - edge)
    return Smoothed(name, t[keep], q_f[keep], v[keep], a[keep], tau_f[keep], settings, resampled, sos, (q_f, v, a), keep,
                    log)
