r"""Zero-phase Butterworth low-pass, then differences on the real timestamps.

The positions of each joint are filtered forwards and backwards by a
Butterworth low-pass of order :math:`p` and cut-off :math:`f_c`
(:func:`scipy.signal.sosfiltfilt`, odd extension over
:math:`\min(N - 1, 3p f_s/f_c)` rows, about three time constants), so the
magnitude response is :math:`|H(f)|^2 = 1/(1 + (f/f_c)^{2p})` and the phase 0;
the rows are taken as uniform at :math:`f_s = 1/\mathrm{median}(\Delta)`.
Velocity and acceleration are the second-order differences of the filtered
positions and of the velocity on the real timestamps
(:func:`~rovo.smoothers.base.gradient`).
"""

from __future__ import annotations

import numpy as np

from rovo.observers.base import Parameter
from rovo.smoothers.base import LinearSmoother, gradient, smoother

ORDER = Parameter("order", "", "Butterworth order p (the zero-phase filter squares its magnitude)", default=4,
                  low=2, high=8, integer=True, log_scale=False, per_joint=False, minimum=1, maximum=12)
CUTOFF = Parameter("cutoff", "Hz", "cut-off frequency f_c of the low-pass", default=10.0, low=0.5, high=100.0)


def zero_phase_lowpass(t: np.ndarray, Y: np.ndarray, order: int, cutoff: float) -> np.ndarray:
    """The columns ``Y`` ``(N, K)`` filtered forwards and backwards (module docstring); ``ValueError`` for a cut-off at or above Nyquist."""
    from scipy import signal

    fs = 1.0 / float(np.median(np.diff(t)))
    if not cutoff < 0.5 * fs:
        raise ValueError(f"cutoff must be below half the sampling rate ({0.5 * fs:.6g} Hz), got {cutoff:g} Hz")
    sos = signal.butter(int(order), cutoff, fs=fs, output="sos")
    padlen = int(min(Y.shape[0] - 1, 3 * order * fs / cutoff))
    return signal.sosfiltfilt(sos, Y, axis=0, padtype="odd", padlen=padlen)


@smoother
class ZeroPhaseButterworth(LinearSmoother):
    """Zero-phase Butterworth low-pass and differences on the real timestamps (module docstring).

    Parameters
    ----------
    n_dof : int or ArmModel
        Number of joints.
    order : int
        Butterworth order (1 to 12).
    cutoff : array_like
        Cut-off (Hz) per joint, > 0 and below half the sampling rate.
    """

    parameters = (ORDER, CUTOFF)

    def columns(self, t, Y, joint):
        v = gradient(zero_phase_lowpass(t, Y, self.order, float(self.cutoff[joint])), t)
        return v, gradient(v, t)


__all__ = ["CUTOFF", "ORDER", "ZeroPhaseButterworth", "zero_phase_lowpass"]
