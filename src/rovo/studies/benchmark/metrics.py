r"""Scores of a velocity estimate against the truth: RMS error per window and the lag.

**Lag.** The delay :math:`d` that best aligns the estimate with the truth,
the maximiser of their cross-correlation

.. math::

    c(d) = \sum_i \big(v(t_i) - \bar v\big)\big(\hat v(t_i + d) - \bar{\hat v}\big),

searched over :math:`|d| \le` ``max_lag`` on a uniform grid (both signals
resampled linearly at the median interval, so logs with gaps and jitter
work), with a parabola through the best grid point and its neighbours for
the sub-sample part. The sum runs over the same rows of the truth for every
shift (all but ``max_lag`` at either end) and is divided by the norm of the
estimate over the rows it meets — the correlation coefficient — so that
neither the shrinking overlap of a plain correlation nor the changing energy
of the shifted window moves the maximum (by Cauchy–Schwarz, for a delayed
copy it is exactly at the delay). A positive lag means the estimate trails the truth.
Before the correlation both signals pass the same zero-phase low-pass
(4th-order Butterworth, forwards and backwards, at ``smooth_hz``, 20 Hz by
default — above the benchmark's motions): filtering both alike leaves a pure
delay where it is, and it keeps an estimator's noise (the difference's is
mostly at high frequencies) from moving the broad maximum of a slow motion's
correlation by milliseconds. So the lag separates an estimator's delay from
its noise (the RMS error mixes both).
"""

from __future__ import annotations

import numpy as np

__all__ = ["lag", "rms_per_joint"]


def rms_per_joint(v_hat, v_true, mask) -> np.ndarray:
    """RMS of ``v_hat - v_true`` per joint over the rows where ``mask`` holds (rad/s); NaN if none does."""
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return np.full(np.shape(v_true)[-1], np.nan)
    err = np.asarray(v_hat)[mask] - np.asarray(v_true)[mask]
    return np.sqrt(np.mean(err**2, axis=0))


def lag(t, estimate, truth, *, max_lag: float = 0.2, smooth_hz: float | None = 20.0) -> np.ndarray:
    """The delay (s) of ``estimate`` behind ``truth`` per joint, by cross-correlation (module docstring).

    Parameters
    ----------
    t : array_like, shape (N,)
        Increasing sample times (s), not necessarily uniform.
    estimate, truth : array_like, shape (N,) or (N, n)
        The two signals at ``t``.
    max_lag : float
        Largest delay searched, either sign (s).
    smooth_hz : float or None
        Cut-off of the common zero-phase low-pass (Hz); ``None`` (or at or
        above the Nyquist frequency): none.

    Returns
    -------
    ndarray, shape (n,) (a float for 1-D input)
        NaN for a joint whose truth does not move, or whose best delay is at
        the edge of the search (no maximum inside it).
    """
    t = np.asarray(t, dtype=float)
    x, y = np.asarray(truth, dtype=float), np.asarray(estimate, dtype=float)
    scalar = x.ndim == 1
    x, y = (a.reshape(a.shape[0], -1) for a in (x, y))
    if x.shape != y.shape or x.shape[0] != t.shape[0]:
        raise ValueError(f"t, estimate and truth must have matching rows, got {t.shape}, {y.shape}, {x.shape}")
    if t.size < 4 or not np.all(np.diff(t) > 0):
        raise ValueError("t must hold at least 4 strictly increasing times")
    h = float(np.median(np.diff(t)))
    grid = np.arange(t[0], t[-1] + 0.5 * h, h)
    K = max(1, int(round(max_lag / h)))
    if grid.size < 2 * K + 4:
        raise ValueError(f"the signals ({t[-1] - t[0]:.3g} s) must be longer than twice max_lag ({max_lag:g} s)")
    smooth = None
    if smooth_hz is not None and smooth_hz < 0.5 / h:
        from scipy.signal import butter

        smooth = butter(4, smooth_hz, fs=1.0 / h, output="sos")
    out = np.full(x.shape[1], np.nan)
    for j in range(x.shape[1]):
        a = np.interp(grid, t, x[:, j])
        b = np.interp(grid, t, y[:, j])
        if smooth is not None:
            from scipy.signal import sosfiltfilt

            a, b = sosfiltfilt(smooth, a), sosfiltfilt(smooth, b)
        a, b = a - a.mean(), b - b.mean()
        if not np.any(np.abs(a) > 1e-12 * max(1.0, np.abs(b).max(initial=0.0))):
            continue
        shifts = np.arange(-K, K + 1)
        core = a[K:a.size - K]
        c = np.lib.stride_tricks.sliding_window_view(b, core.size) @ core  # c[K + k] = sum_i a[i] b[i + k]
        energy = np.concatenate([[0.0], np.cumsum(b**2)])
        c = c / np.sqrt(np.maximum(energy[core.size:] - energy[:-core.size], 1e-300))
        k = int(np.argmax(c))
        if k == 0 or k == c.size - 1:
            continue
        denom = c[k - 1] - 2 * c[k] + c[k + 1]
        frac = 0.5 * (c[k - 1] - c[k + 1]) / denom if denom < 0 else 0.0
        out[j] = (shifts[k] + frac) * h
    return float(out[0]) if scalar else out
