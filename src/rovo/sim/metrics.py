r"""Performance metrics of the thesis's tables (SPEC 7).

All take arrays shaped ``(..., N, n)`` (time on the second-last axis) and
return ``(..., n)``, one value per joint.

* The "1-norm" of Tables 3.2, 3.3, 5.1 and ":math:`\|\tau\|_1`" of 4.1 are
  the mean absolute value over the run after the first second (the 1 s
  transient is excluded in chapters 3–4).
* The ":math:`\infty`-norm" of Table 4.1 is the maximum absolute value after
  the first second.
* Torque chatter (3.6.1): :math:`\max |\tau - \tau_{lp}|` over
  :math:`t \ge 1` s, :math:`\tau_{lp}` a zero-phase 4th-order Butterworth
  low-pass at 10 Hz.
"""

from __future__ import annotations

import numpy as np

from rovo.sim.loop import Trace

TRANSIENT_S = 1.0
CHATTER_CUTOFF_HZ = 10.0
CHATTER_LIMIT_NM = (6.2, 2.5)  # 2 % of the PUMA joints' torque limits (3.6.1)


def _window(t: np.ndarray, t_from: float) -> np.ndarray:
    keep = t >= t_from - 1e-12
    if not keep.any():
        raise ValueError(f"no samples at or after t_from = {t_from} s (run ends at {t[-1]} s)")
    return keep


def mean_abs(x, t, t_from: float = TRANSIENT_S) -> np.ndarray:
    """Mean of ``|x|`` over ``t >= t_from`` (the thesis's "1-norm")."""
    return np.mean(np.abs(np.asarray(x)[..., _window(t, t_from), :]), axis=-2)


def max_abs(x, t, t_from: float = TRANSIENT_S) -> np.ndarray:
    """Maximum of ``|x|`` over ``t >= t_from`` (the thesis's "∞-norm")."""
    return np.max(np.abs(np.asarray(x)[..., _window(t, t_from), :]), axis=-2)


def rms(x, t, t_from: float = TRANSIENT_S) -> np.ndarray:
    """Root mean square of ``x`` over ``t >= t_from``."""
    return np.sqrt(np.mean(np.square(np.asarray(x)[..., _window(t, t_from), :]), axis=-2))


def chatter(tau, t, dt: float, t_from: float = TRANSIENT_S, cutoff_hz: float = CHATTER_CUTOFF_HZ) -> np.ndarray:
    """Torque chatter (3.6.1): max ``|tau - lowpass(tau)|`` over ``t >= t_from``.

    The low-pass is a 4th-order Butterworth at ``cutoff_hz``, run forward and
    backward (zero phase) over the whole record. The record is extended at
    both ends by odd reflection over ten periods of the cut-off (or the whole
    record if shorter), so that the filter's start-up transient does not show
    as chatter where the torque is still changing at the ends.
    """
    from scipy.signal import butter, sosfiltfilt  # here, so that importing rovo does not load scipy.signal

    fs = 1.0 / dt
    if cutoff_hz >= fs / 2:
        raise ValueError(f"cutoff_hz ({cutoff_hz}) must be below the Nyquist frequency {fs / 2} Hz")
    sos = butter(4, cutoff_hz, fs=fs, output="sos")
    n_samples = np.shape(tau)[-2]
    padlen = min(n_samples - 1, int(round(10 * fs / cutoff_hz)))
    smooth = sosfiltfilt(sos, tau, axis=-2, padlen=padlen)
    return max_abs(np.asarray(tau) - smooth, t, t_from)


def rise_time(t, q, q_start, q_target) -> np.ndarray:
    """10–90 % rise time (s) of a step from ``q_start`` to ``q_target`` (NaN if never reached)."""
    frac = (np.asarray(q) - q_start) / (q_target - q_start)  # 0 -> 1 along the step
    return _first_time(t, frac >= 0.9) - _first_time(t, frac >= 0.1)


def settling_time(t, q, q_start, q_target, band: float = 0.02) -> np.ndarray:
    """Time (s) after which ``q`` stays within ``band`` x step size of the target (NaN if it never does)."""
    err = np.abs((np.asarray(q) - q_target) / (q_target - q_start))
    outside = err > band
    # index of the last sample outside the band, per (batch, joint)
    last = np.where(outside.any(axis=-2), outside.shape[-2] - 1 - np.argmax(outside[..., ::-1, :], axis=-2), -1)
    settled = ~outside[..., -1, :]
    idx = np.minimum(last + 1, len(t) - 1)
    return np.where(settled, np.asarray(t)[idx], np.nan)


def overshoot(q, q_start, q_target) -> np.ndarray:
    """Largest excursion past the target in the direction of the step (same unit as ``q``), ≥ 0."""
    direction = np.sign(q_target - q_start)
    return np.maximum(np.max((np.asarray(q) - q_target) * direction, axis=-2), 0.0)


def _first_time(t, condition) -> np.ndarray:
    hit = condition.any(axis=-2)
    return np.where(hit, np.asarray(t)[np.argmax(condition, axis=-2)], np.nan)


def trace_metrics(trace: Trace, t_from: float = TRANSIENT_S) -> dict[str, np.ndarray]:
    """The tracking metrics of the tables, per run and joint, in degrees, seconds and N m.

    ``pos_err_*`` and ``vel_err_*`` compare the true motion with the desired
    one; ``vel_est_rms_deg_s`` is the RMS of the estimate's error
    :math:`\\hat v - \\dot q` against the plant's true velocity.
    """
    deg = np.rad2deg
    pos_err, vel_err = deg(trace.q - trace.q_ref), deg(trace.v - trace.v_ref)
    t = trace.t
    return {
        "pos_err_mean_deg": mean_abs(pos_err, t, t_from),
        "vel_err_mean_deg_s": mean_abs(vel_err, t, t_from),
        "pos_err_max_deg": max_abs(pos_err, t, t_from),
        "vel_err_max_deg_s": max_abs(vel_err, t, t_from),
        "torque_mean_nm": mean_abs(trace.tau, t, t_from),
        "chatter_nm": chatter(trace.tau, t, trace.dt, t_from),
        "vel_est_rms_deg_s": rms(deg(trace.v_hat - trace.v), t, t_from),
    }


def step_metrics(trace: Trace, q_start, q_target) -> dict[str, np.ndarray]:
    """Rise time, 2 % settling time (s) and overshoot (deg) of a step response."""
    return {
        "rise_time_s": rise_time(trace.t, trace.q, q_start, q_target),
        "settling_time_s": settling_time(trace.t, trace.q, q_start, q_target),
        "overshoot_deg": np.rad2deg(overshoot(trace.q, q_start, q_target)),
    }
