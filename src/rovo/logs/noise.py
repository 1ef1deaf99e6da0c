r"""Characterisation of position-measurement noise from logged positions (thesis Appendix A).

The thesis logged 20 ensembles of joint positions of a GE hydraulic arm with
potentiometers (150 Hz, 11 s each, during teleoperation), separated the noise
"with a 256th order off-line low pass filter with cutoff frequency 30 Hz",
showed its density against a normal one (Fig. 3.2 (d)) and the ensemble-
averaged power spectrum (Fig. 3.2 (e)), noted "the flat spectrum above the
filter cutoff frequency", and found σ_n = 0.0818° "in the 30 Hz–75 Hz band".
This module repeats that procedure on logs ``t,q1..qn`` (s, rad), one
ensemble per file, and states each choice the thesis leaves open.

Method
------
With sampling rate :math:`f_s` and band :math:`[f_l, f_h]`
(default :math:`[30\,\mathrm{Hz}, f_s/2]`, i.e. 30–75 Hz at 150 Hz):

1. **Separation.** :math:`h` is a 256th-order (257-tap, Hamming-window)
   linear-phase FIR low-pass with cut-off :math:`f_l`
   (``scipy.signal.firwin``; the gain is 1/2 at :math:`f_l`). Its taps are
   symmetric, so applying it *centred* is zero-phase:

   .. math:: \bar q(i) = \sum_{k=0}^{256} h_k\, q(i + 128 - k), \qquad
             w(i) = q(i) - \bar q(i),

   whose frequency response is the real amplitude
   :math:`A(f) = \sum_k h_k \cos(2\pi f (k-128)/f_s)`; the noise
   :math:`w` is :math:`q` seen through :math:`1 - A(f)`. The sum is
   evaluated only where all 257 taps fall on measured samples
   (``scipy.signal.convolve(..., mode="valid")``), so the first and last 128
   samples of each record are spent on the filter's span rather than on
   invented padding; a record needs at least 512 samples (the span plus one
   spectral segment). A single centred pass is preferred to ``filtfilt``,
   which would square the response (an effective 512th order, gain 1/4 at
   the cut-off) and pad the ends with reflected samples.

2. **Spectrum.** Per record, the one-sided power spectral density of
   :math:`w` by Welch's method (Hann window, 256-sample segments, 50 %
   overlap, mean removed; resolution :math:`\Delta f = f_s/256`), then the
   plain mean over the records (each ensemble weighs the same):
   :math:`S(f)` in rad²/Hz. The DC and Nyquist bins, which scipy stores at
   half the one-sided level because they are not mirrored, are doubled so
   that every bin holds the density level; bin *k* then stands for
   :math:`[f_k - \Delta f/2, f_k + \Delta f/2] \cap [0, f_s/2]` and
   :math:`\sum_k S_k\,|\text{bin}_k| = \overline{w^2}` (Parseval).

3. **σ in the band** (``sigma_band``): the standard deviation of the noise
   component between the band edges,

   .. math:: \sigma_\mathrm{band}^2 = \int_{f_l}^{f_h} S(f)\,df,

   summed bin by bin with each bin weighted by its overlap with the band.
   This is the thesis's "σ in the 30–75 Hz band". (The separation filter's
   transition, about ±1 Hz around :math:`f_l`, takes roughly 0.3 Hz of
   equivalent bandwidth from the band: for white noise σ_band is about
   0.3 % low — kept, because it is the σ of the noise as separated.)

4. **White-noise σ over the full band** (``sigma_full``): the band's flat
   density level extrapolated to :math:`[0, f_s/2]`,

   .. math:: \hat S_0 = \frac{\int_{f_p}^{f_h} S(f)\,df}{f_h - f_p}, \qquad
             \sigma_\mathrm{full}^2 = \hat S_0 \, \frac{f_s}{2},

   where :math:`f_p \ge f_l` is the lowest frequency above which the
   separation filter passes the noise unattenuated, :math:`|(1-A)^2 - 1|
   \le 1\,\%` (about :math:`f_l + 0.9` Hz for this filter). Why: white noise
   of per-sample variance σ² has the one-sided density :math:`2\sigma^2/f_s`
   at every frequency, so its σ is the level times the Nyquist band; the
   level can be read only above the cut-off, where the motion is absent,
   and only where the filter does not shape the residual. Below the cut-off
   the log is dominated by the motion, so the extrapolation is an
   assumption that the noise stays white there — which the flatness check
   tests on the part of the spectrum that can be seen. ``sigma_full`` is
   the σ a simulator should draw per sample (:meth:`NoiseCharacterisation.sensor`).

5. **Flatness.** :math:`[f_p, f_h]` is cut into 5 equal sub-bands and the
   mean level :math:`\bar S_m` of each is taken as in 4; the spectrum is
   called flat if :math:`10\log_{10}(\max_m \bar S_m / \min_m \bar S_m)
   \le 3` dB on every joint. The threshold is set for records like the
   thesis's: for white noise at 150 Hz, 30–75 Hz, twenty 11-s records give
   about 0.3 dB (0.6 dB at most in 15 trials) and a single one about 1.3 dB
   (below 3 dB in 200 of 200 trials); a colour that matters (a low-pass
   corner inside the band gives ~30 dB, a random walk ~3.5 dB, a hum line)
   exceeds it. With much less data the sub-band levels scatter more and
   white noise can fail the check (a single 600-sample record: 64 % of
   trials), so ``welch_segments`` (the number of spectral segments averaged)
   is reported beside it. Each sub-band must span at least 2 spectral bins,
   which bounds how narrow a band can be.

Other choices: the sampling rate is taken from each record's timestamps,
:math:`f_s = (N-1)/(t_{N-1} - t_0)`; every period must lie within 5 % of the
mean period (the filter assumes uniform sampling; the tolerance absorbs
timestamps rounded in the log), and the records' rates must agree within
1 % (their mean is used). An upper band edge within 1 % above :math:`f_s/2`
is taken as :math:`f_s/2` (so ``30,75`` works for timestamps rounded near
150 Hz). Every problem raises a ``ValueError`` (a :class:`rovo.logs.LogError`
for a file) whose one-line message names the file or argument.

References
----------
M. Erlic, *Manipulator Control Using Reduced Order Velocity Observers*,
University of Victoria, Appendix A and Fig. 3.2.
"""

from __future__ import annotations

import csv
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rovo._util.checks import positive_scalar
from rovo.logs.csv import format_rows, prepare_directory, read_table, write_atomic
from rovo.logs.sensor import PositionSensor

__all__ = [
    "NoiseCharacterisation",
    "characterise",
    "characterise_files",
    "read_position_log",
    "separate_noise",
    "separation_filter",
    "synthesize",
    "write_synthetic_logs",
]

FILTER_ORDER = 256
"""Order of the separation FIR (257 taps), Appendix A."""
SEGMENT = 256
"""Welch segment length (samples); resolution ``fs / SEGMENT``."""
SUB_BANDS = 5
"""Number of sub-bands of the flatness check."""
FLATNESS_THRESHOLD_DB = 3.0
"""Largest max/min ratio of the sub-band levels (dB) for a flat spectrum."""
PASS_TOLERANCE = 0.01
"""The separated noise is taken as unattenuated where ``|(1 - A)² - 1| <= PASS_TOLERANCE``."""
JITTER_TOLERANCE = 0.05
"""Largest relative deviation of one sample period from a record's mean period."""
RATE_TOLERANCE = 0.01
"""Largest relative difference of the records' sampling rates."""
DEFAULT_CUTOFF_HZ = 30.0
"""Default lower band edge (the thesis's cut-off)."""


# --------------------------------------------------------------------------- reading


def _joint_count(path) -> int:
    """Highest ``k`` of the ``q<k>`` columns of the header (1 if none or unreadable).

    When the header cannot be read or has no ``q`` column, the reader of
    :mod:`rovo.logs` then reports the problem (file not found, empty file,
    missing column q1, ...).
    """
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            header = next((row for row in csv.reader(f) if any(x.strip() for x in row)), [])
    except (OSError, UnicodeDecodeError, csv.Error):
        return 1
    names = [h.strip() for h in header]
    if names and names[0].startswith("#"):
        names[0] = names[0][1:].strip()
    ks = [int(m.group(1)) for name in names if (m := re.fullmatch(r"q(\d+)", name))]
    return max(max(ks, default=1), 1)


def read_position_log(path) -> tuple[np.ndarray, np.ndarray]:
    """Read a position log ``t,q1..qn`` (s, rad); the joint count comes from the header.

    Parameters
    ----------
    path : str or os.PathLike
        CSV file with one header line. Columns are found by name; other
        columns (e.g. ``tau1``) are ignored. The format rules are those of
        :mod:`rovo.logs` (optional ``#`` on the header, blank lines skipped).

    Returns
    -------
    t : ndarray, shape (N,)
        Sample times (s), strictly increasing.
    q : ndarray, shape (N, n)
        Measured positions (rad).

    Raises
    ------
    LogError
        Naming the file: not found, missing column (e.g. ``q2`` when ``q3``
        is present), non-numeric or non-finite value (row and column), time
        not strictly increasing (row), fewer than 2 rows.
    """
    return read_table(path, ("q",), _joint_count(path))


# --------------------------------------------------------------------------- numerics


def separation_filter(fs: float, cutoff: float, order: int = FILTER_ORDER) -> np.ndarray:
    """Taps of the linear-phase FIR low-pass separating motion from noise.

    ``scipy.signal.firwin(order + 1, cutoff, fs=fs)``: Hamming window, gain
    1/2 at ``cutoff``; symmetric taps, so the centred application of
    :func:`separate_noise` is zero-phase.
    """
    fs = positive_scalar(fs, "fs")
    cutoff = positive_scalar(cutoff, "cutoff")
    if not cutoff < fs / 2:
        raise ValueError(f"cutoff must be below fs/2 = {fs / 2:g} Hz, got {cutoff:g} Hz")
    if int(order) != order or order < 2 or order % 2:
        raise ValueError(f"order must be an even integer >= 2, got {order!r}")
    from scipy import signal  # imported here: scipy.signal takes most of a second to load, and the CLI reads this module

    return signal.firwin(int(order) + 1, cutoff, fs=fs)


def zero_phase_response(taps: np.ndarray, f, fs: float) -> np.ndarray:
    r"""Real amplitude :math:`A(f) = \sum_k h_k \cos(2\pi f (k - M)/f_s)` of the centred filter, ``M = order/2``."""
    taps = np.asarray(taps, dtype=float)
    k = np.arange(taps.size) - (taps.size - 1) / 2
    return np.cos(2 * np.pi * np.outer(np.asarray(f, dtype=float), k) / fs) @ taps


def separate_noise(q, taps: np.ndarray) -> np.ndarray:
    r"""The noise :math:`w = q - \bar q` of a record, :math:`\bar q` the centred FIR low-pass.

    Parameters
    ----------
    q : array_like, shape (N, n)
        Positions, uniformly sampled.
    taps : ndarray, shape (order + 1,)
        From :func:`separation_filter` (odd length, symmetric).

    Returns
    -------
    ndarray, shape (N - order, n)
        The noise at samples ``order/2 .. N - 1 - order/2``: only where the
        filter's span lies on measured samples (no padding).
    """
    q = np.asarray(q, dtype=float)
    m = (len(taps) - 1) // 2
    if q.ndim != 2 or q.shape[0] < len(taps):
        raise ValueError(f"q must have shape (N, n) with N >= {len(taps)}, got shape {q.shape}")
    from scipy import signal

    smooth = signal.convolve(q, np.asarray(taps, dtype=float)[:, None], mode="valid")
    return q[m : q.shape[0] - m] - smooth


def _density(w: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch PSD of ``w`` (N, n) with every bin at the density level (DC, Nyquist doubled)."""
    from scipy import signal

    f, p = signal.welch(w, fs, window="hann", nperseg=SEGMENT, noverlap=SEGMENT // 2, detrend="constant", axis=0)
    p = p.copy()
    p[0] *= 2
    if SEGMENT % 2 == 0:
        p[-1] *= 2
    return f, p


def _overlap(f: np.ndarray, fs: float, a: float, b: float) -> np.ndarray:
    """Width of ``[a, b]`` covered by each bin ``[f_k - df/2, f_k + df/2] ∩ [0, fs/2]``."""
    df = f[1] - f[0]
    lo = np.maximum(np.maximum(f - df / 2, 0.0), a)
    hi = np.minimum(np.minimum(f + df / 2, fs / 2), b)
    return np.clip(hi - lo, 0.0, None)


def _band_power(f, S, fs, a, b) -> np.ndarray:
    """Integral of ``S`` over ``[a, b]``, per joint."""
    return _overlap(f, fs, a, b) @ S


def _band_level(f, S, fs, a, b) -> np.ndarray:
    """Mean density over ``[a, b]``, per joint."""
    w = _overlap(f, fs, a, b)
    return (w @ S) / w.sum()


def _passband_start(taps, fs, lo, hi) -> float:
    """Lowest ``f_p >= lo`` above which ``|(1 - A)² - 1| <= PASS_TOLERANCE`` up to ``hi``."""
    grid = np.linspace(lo, hi, 4097)
    bad = np.abs((1 - zero_phase_response(taps, grid, fs)) ** 2 - 1) > PASS_TOLERANCE
    if not bad.any():
        return float(lo)
    last = int(np.flatnonzero(bad).max())
    return float(grid[min(last + 1, grid.size - 1)])


def _sampling_rate(t: np.ndarray, name: str) -> float:
    period = (t[-1] - t[0]) / (t.size - 1)
    dev = np.abs(np.diff(t) - period)
    if dev.max() > JITTER_TOLERANCE * period:
        i = int(np.argmax(dev)) + 1
        raise ValueError(
            f"{name}: sampling is not uniform: t[{i}] - t[{i - 1}] = {t[i] - t[i - 1]:.6g} s "
            f"differs from the mean period {period:.6g} s by more than {JITTER_TOLERANCE:.0%}"
        )
    return 1.0 / period


def _check_record(t, q, name: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        t, q = np.asarray(t, dtype=float), np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: t and q must be numeric arrays") from None
    for label, arr in (("t", t), ("q", q)):
        if not np.all(np.isfinite(arr)):
            bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
            raise ValueError(f"{name}: {label} must be finite; first bad entry at index {bad}")
    if q.ndim == 1:
        q = q[:, None]
    if t.ndim != 1 or q.ndim != 2 or q.shape[0] != t.shape[0] or q.shape[1] == 0:
        raise ValueError(f"{name}: t must have shape (N,) and q shape (N, n), got {t.shape} and {q.shape}")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        i = int(np.argmax(np.diff(t) <= 0)) + 1
        raise ValueError(f"{name}: time does not strictly increase at sample {i} (t = {t[i]!r} after {t[i - 1]!r})")
    need = 2 * FILTER_ORDER
    if t.size < need:
        raise ValueError(
            f"{name}: record too short: {t.size} samples, the {FILTER_ORDER}th-order filter needs at least "
            f"{need} ({FILTER_ORDER} for its span and {SEGMENT} for one spectral segment)"
        )
    return t, q


def _check_band(band, fs: float) -> tuple[float, float]:
    nyq = fs / 2
    if band is None:
        band = (DEFAULT_CUTOFF_HZ, nyq)
    try:
        lo, hi = (float(x) for x in band)
    except (TypeError, ValueError):
        raise ValueError(f"band must be two numbers lo,hi in Hz, got {band!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ValueError(f"band edges must be finite, got {lo:g}, {hi:g} Hz")
    if nyq < hi <= nyq * (1 + RATE_TOLERANCE):
        hi = nyq  # timestamps rounded in the log put fs slightly off its nominal value
    if not lo < hi:
        raise ValueError(f"band edges must increase, got {lo:g}, {hi:g} Hz")
    if not (0 < lo and hi <= nyq):
        raise ValueError(f"band edges must lie in (0, fs/2] = (0, {nyq:g}] Hz, got {lo:g}, {hi:g} Hz")
    return lo, hi


# --------------------------------------------------------------------------- result


@dataclass(frozen=True)
class NoiseCharacterisation:
    """Result of :func:`characterise`: the noise of a set of records (SI units; ``*_deg`` in degrees).

    Attributes
    ----------
    names : tuple of str
        One name per record (the file paths for :func:`characterise_files`).
    fs : float
        Sampling rate (Hz).
    band : (float, float)
        Band edges :math:`f_l, f_h` (Hz); :math:`f_l` is the separation cut-off.
    level_band : (float, float)
        :math:`[f_p, f_h]`, where the flat level and the flatness are read.
    frequencies : ndarray, shape (F,)
        Frequencies of the spectrum (Hz), ``0 .. fs/2`` in steps of ``fs/256``.
    psd : ndarray, shape (F, n)
        Ensemble-averaged one-sided PSD of the separated noise (rad²/Hz).
    noise : tuple of ndarray, each (M_i, n)
        The separated noise of each record (rad).
    sigma_band : ndarray, shape (n,)
        σ of the noise in the band (rad), step 3 of the module docstring.
    sigma_full : ndarray, shape (n,)
        White-noise σ over ``[0, fs/2]`` (rad), step 4.
    psd_level : ndarray, shape (n,)
        Flat density level :math:`\\hat S_0` (rad²/Hz).
    flatness_db : ndarray, shape (n,)
        Max/min ratio of the sub-band levels (dB), step 5.
    flatness_threshold_db : float
        Threshold of ``flat``.
    filter_order : int
        Order of the separation filter.
    """

    names: tuple
    fs: float
    band: tuple
    level_band: tuple
    frequencies: np.ndarray
    psd: np.ndarray
    noise: tuple
    sigma_band: np.ndarray
    sigma_full: np.ndarray
    psd_level: np.ndarray
    flatness_db: np.ndarray
    flatness_threshold_db: float = FLATNESS_THRESHOLD_DB
    filter_order: int = FILTER_ORDER

    def __post_init__(self):
        for arr in (self.frequencies, self.psd, self.sigma_band, self.sigma_full, self.psd_level, self.flatness_db, *self.noise):
            arr.flags.writeable = False

    @property
    def n_joints(self) -> int:
        """Number of joints ``n``."""
        return self.psd.shape[1]

    @property
    def welch_segments(self) -> int:
        """Number of Welch segments averaged in ``psd``, over all records."""
        return sum((n.shape[0] - SEGMENT) // (SEGMENT // 2) + 1 for n in self.noise)

    @property
    def flat(self) -> bool:
        """True if the spectrum is flat (``flatness_db <= flatness_threshold_db``) on every joint."""
        return bool(np.all(self.flatness_db <= self.flatness_threshold_db))

    @property
    def sigma_band_deg(self) -> np.ndarray:
        """``sigma_band`` in degrees."""
        return np.rad2deg(self.sigma_band)

    @property
    def sigma_full_deg(self) -> np.ndarray:
        """``sigma_full`` in degrees."""
        return np.rad2deg(self.sigma_full)

    def sensor(self, joint: int | None = None, *, estimate: str = "full") -> PositionSensor:
        """The measured noise as a :class:`rovo.logs.sensor.PositionSensor` for :func:`rovo.simulate`.

        Parameters
        ----------
        joint : int, optional
            0-based joint index (column ``q{joint + 1}``); default: the largest
            σ over the joints (the sensor draws one σ for every joint, and the
            noisiest joint is the conservative choice).
        estimate : {"full", "band"}
            ``"full"`` (default) uses ``sigma_full``: the simulator draws
            white noise i.i.d. per sample, whose per-sample σ *is* the
            full-band σ. ``"band"`` uses ``sigma_band``, as the thesis did
            when it simulated with its band σ of 0.0818°; for white noise that
            draws a σ smaller by :math:`\\sqrt{(f_h - f_l)/(f_s/2)}`
            (0.77 for 30–75 Hz at 150 Hz).
        """
        if estimate not in ("full", "band"):
            raise ValueError(f"estimate must be one of ['band', 'full'], got {estimate!r}")
        sigma = self.sigma_full if estimate == "full" else self.sigma_band
        if joint is None:
            return PositionSensor(std=float(sigma.max()))
        if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)) or not 0 <= joint < self.n_joints:
            raise ValueError(f"joint must be an integer in [0, {self.n_joints - 1}], got {joint!r}")
        return PositionSensor(std=float(sigma[joint]))

    def density_deg(self, joint: int, bins: int = 60) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Density of the separated noise of ``joint`` (pooled over records) and the normal one (Fig. 3.2 (d)).

        Returns
        -------
        x : ndarray
            Bin centres (deg), over ±4 standard deviations.
        empirical : ndarray
            Histogram density (1/deg), normalised by the number of samples.
        normal : ndarray
            Normal density with the samples' mean and standard deviation.
        """
        w = np.rad2deg(np.concatenate([n[:, joint] for n in self.noise]))
        mu, s = float(w.mean()), float(w.std())
        s = s if s > 0 else 1e-12
        edges = np.linspace(mu - 4 * s, mu + 4 * s, bins + 1)
        counts, _ = np.histogram(w, edges)
        x = 0.5 * (edges[1:] + edges[:-1])
        empirical = counts / (w.size * (edges[1] - edges[0]))
        normal = np.exp(-0.5 * ((x - mu) / s) ** 2) / (s * np.sqrt(2 * np.pi))
        return x, empirical, normal

    def to_json(self) -> dict:
        """The numbers as a JSON-ready dict (degrees, Hz)."""
        return {
            "files": len(self.names),
            "fs_hz": float(self.fs),
            "band_hz": [float(self.band[0]), float(self.band[1])],
            "cutoff_hz": float(self.band[0]),
            "filter_order": int(self.filter_order),
            "joints": int(self.n_joints),
            "samples_per_file": [int(n.shape[0]) for n in self.noise],
            "welch_segments": int(self.welch_segments),
            "sigma_band_deg": self.sigma_band_deg.tolist(),
            "sigma_full_deg": self.sigma_full_deg.tolist(),
            "psd_level_deg2_per_hz": np.rad2deg(np.rad2deg(self.psd_level)).tolist(),
            "level_band_hz": [float(self.level_band[0]), float(self.level_band[1])],
            "flat": self.flat,
            "flatness_db": [float(x) for x in self.flatness_db],
            "flatness_threshold_db": float(self.flatness_threshold_db),
        }


# --------------------------------------------------------------------------- entry points


def _check_ensembles(records, names):
    """``(records, names, fs)``: every record checked, with one joint count and one rate (their mean, Hz)."""
    records = list(records)
    if not records:
        raise ValueError("records must hold at least one (t, q) record")
    names = [f"record {i + 1}" for i in range(len(records))] if names is None else [str(n) for n in names]
    if len(names) != len(records):
        raise ValueError(f"names must have one entry per record ({len(records)}), got {len(names)}")
    checked, rates = [], []
    for (t, q), name in zip(records, names):
        t, q = _check_record(t, q, name)
        if checked and q.shape[1] != checked[0][1].shape[1]:
            raise ValueError(
                f"{name}: has {q.shape[1]} joint(s) but {names[0]} has {checked[0][1].shape[1]}"
            )
        rate = _sampling_rate(t, name)
        if rates and abs(rate - rates[0]) > RATE_TOLERANCE * rates[0]:
            raise ValueError(
                f"{name}: sampling rate {rate:.6g} Hz differs from {rates[0]:.6g} Hz of {names[0]} "
                f"by more than {RATE_TOLERANCE:.0%}"
            )
        checked.append((t, q))
        rates.append(rate)
    return checked, names, float(np.mean(rates))


def _check_spectrum(p: np.ndarray, q: np.ndarray, name: str) -> None:
    """Raise if a record's noise spectrum overflowed (positions far beyond radians, e.g. 1e300)."""
    bad = ~np.all(np.isfinite(p), axis=0)
    if bad.any():
        j = int(np.argmax(bad))
        raise ValueError(
            f"{name}: the noise spectrum of q{j + 1} overflows (positions up to {np.abs(q[:, j]).max():.3g}): "
            "the positions must be in rad"
        )


def characterise(records, band=None, *, names=None) -> NoiseCharacterisation:
    """Characterise the noise of position records, one ensemble each (method in the module docstring).

    Parameters
    ----------
    records : sequence of (t, q)
        ``t`` (N,) in s and ``q`` (N, n) in rad, uniformly sampled at one
        rate, at least 512 samples each; ``n`` the same for all.
    band : (float, float), optional
        Band edges ``lo, hi`` (Hz), ``0 < lo < hi <= fs/2``; ``lo`` is the
        separation cut-off. Default ``(30, fs/2)``.
    names : sequence of str, optional
        Names used in messages and kept in the result (default ``record 1`` ...).

    Returns
    -------
    NoiseCharacterisation

    Raises
    ------
    ValueError
        Naming the record or argument: no records, bad shapes, non-finite
        values, time not increasing, a record too short, non-uniform
        sampling, rates that differ, different joint counts, band edges out
        of range or not increasing, a band too narrow for the flatness check,
        positions so large that their spectrum overflows.
    """
    checked, names, fs = _check_ensembles(records, names)
    lo, hi = _check_band(band, fs)

    taps = separation_filter(fs, lo)
    with warnings.catch_warnings():  # overflow of huge positions: reported by _check_spectrum
        warnings.simplefilter("ignore", RuntimeWarning)
        noise = tuple(separate_noise(q, taps) for _, q in checked)
        spectra = [_density(w, fs) for w in noise]
    for name, (_, q), (_, p) in zip(names, checked, spectra):
        _check_spectrum(p, q, name)
    f = spectra[0][0]
    S = np.mean([p for _, p in spectra], axis=0)

    sigma_band = np.sqrt(_band_power(f, S, fs, lo, hi))
    f_p = _passband_start(taps, fs, lo, hi)
    df = f[1] - f[0]
    if (hi - f_p) < 2 * SUB_BANDS * df:
        raise ValueError(
            f"band {lo:g}-{hi:g} Hz is too narrow: the flat level is read on {f_p:.3g}-{hi:g} Hz, which must span "
            f"at least {2 * SUB_BANDS * df:.3g} Hz ({2 * SUB_BANDS} bins of fs/{SEGMENT} = {df:.3g} Hz)"
        )
    level = _band_level(f, S, fs, f_p, hi)
    sigma_full = np.sqrt(level * fs / 2)
    edges = np.linspace(f_p, hi, SUB_BANDS + 1)
    sub = np.array([_band_level(f, S, fs, a, b) for a, b in zip(edges[:-1], edges[1:])])
    with np.errstate(divide="ignore", invalid="ignore"):
        flatness = 10 * np.log10(sub.max(axis=0) / sub.min(axis=0))
    flatness = np.where(np.isfinite(flatness), flatness, np.inf)
    return NoiseCharacterisation(
        names=tuple(names),
        fs=fs,
        band=(lo, hi),
        level_band=(f_p, hi),
        frequencies=f,
        psd=S,
        noise=noise,
        sigma_band=sigma_band,
        sigma_full=sigma_full,
        psd_level=level,
        flatness_db=flatness,
    )


def characterise_files(paths, band=None) -> NoiseCharacterisation:
    """:func:`characterise` of position logs ``t,q1..qn`` read by :func:`read_position_log`.

    Raises
    ------
    LogError or ValueError
        As :func:`read_position_log` and :func:`characterise`, naming the file.
    """
    paths = [Path(p) for p in paths]
    if not paths:
        raise ValueError("give at least one log file")
    return characterise([read_position_log(p) for p in paths], band, names=[str(p) for p in paths])


# --------------------------------------------------------------------------- synthetic logs

MOTION_COMPONENTS = 4
"""Sinusoids per joint in a synthetic motion."""
MOTION_MAX_HZ = 2.0
"""Highest frequency of a synthetic motion component (Hz)."""


def synthesize(
    *, sigma_deg: float = 0.0818, ensembles: int = 20, rate: float = 150.0, duration: float = 11.0, seed: int = 0, joints: int = 2
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Position records like the thesis's GE-arm logs: a smooth motion plus white Gaussian noise.

    Per record and joint the motion is an offset uniform in ±30° plus
    ``MOTION_COMPONENTS`` sinusoids with frequencies uniform in
    0.05–2 Hz, amplitudes uniform in 2–15° and uniform phases (a slow,
    teleoperation-like motion, Fig. 3.2 (a)); the noise is i.i.d.
    :math:`N(0, \\sigma^2)` per sample and joint. Everything is drawn from
    ``numpy.random.default_rng(seed)``, so the records are reproducible.

    Parameters
    ----------
    sigma_deg : float
        Per-sample noise σ (deg), ``>= 0``; this is the white, full-band σ.
    ensembles : int
        Number of records.
    rate : float
        Sampling rate (Hz).
    duration : float
        Record length (s); ``round(duration * rate)`` samples at ``t = i / rate``.
    seed : int
        Seed of the generator.
    joints : int
        Number of joints.

    Returns
    -------
    list of (t, q)
        ``t`` (N,) in s, ``q`` (N, joints) in rad.
    """
    sigma_deg = float(sigma_deg)
    if not (np.isfinite(sigma_deg) and sigma_deg >= 0):
        raise ValueError(f"sigma_deg must be finite and >= 0, got {sigma_deg!r}")
    for value, name in ((ensembles, "ensembles"), (joints, "joints")):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ValueError(f"{name} must be a positive integer, got {value!r}")
    rate = positive_scalar(rate, "rate")
    duration = positive_scalar(duration, "duration")
    n_samples = int(round(duration * rate))
    if n_samples < 2:
        raise ValueError(f"duration * rate must give at least 2 samples, got {duration:g} s at {rate:g} Hz")
    rng = np.random.default_rng(seed)
    t = np.arange(n_samples) / rate
    records = []
    for _ in range(ensembles):
        shape = (MOTION_COMPONENTS, joints)
        freq = rng.uniform(0.05, MOTION_MAX_HZ, shape)
        amp = np.deg2rad(rng.uniform(2.0, 15.0, shape))
        phase = rng.uniform(0.0, 2 * np.pi, shape)
        offset = np.deg2rad(rng.uniform(-30.0, 30.0, joints))
        motion = offset + np.einsum("cj,ncj->nj", amp, np.sin(2 * np.pi * freq * t[:, None, None] + phase))
        noise = np.deg2rad(sigma_deg) * rng.standard_normal((n_samples, joints))
        records.append((t.copy(), motion + noise))
    return records


def write_synthetic_logs(out_dir, **kwargs) -> list[Path]:
    """Write :func:`synthesize` records as ``OUT_DIR/noise_01.csv ...`` (header ``t,q1..qn``).

    The directory is created if needed; files of the same names are
    replaced (each atomically). Keyword arguments are those of
    :func:`synthesize`. Returns the paths written.
    """
    records = synthesize(**kwargs)  # validate before touching the disk
    out_dir = prepare_directory(out_dir)
    width = max(2, len(str(len(records))))
    paths = []
    for k, (t, q) in enumerate(records, start=1):
        path = out_dir / f"noise_{k:0{width}d}.csv"
        header = ",".join(["t"] + [f"q{j}" for j in range(1, q.shape[1] + 1)]) + "\n"
        write_atomic(path, header + format_rows(t, q))
        paths.append(path)
    return paths
