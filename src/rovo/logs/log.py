"""A log: timestamps, measured positions and applied torques, checked once; the errors and warnings of reading one."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MIN_INTERVAL", "Log", "LogError", "LogWarning"]


#: Shortest interval between two rows (s): 1 ns, the resolution of ROS time. Rows closer than that are one sample
#: written twice with rounded stamps, not two samples (and no estimator can divide by the interval).
MIN_INTERVAL = 1e-9


class LogError(ValueError):
    """A log or velocity file cannot be read or written; the message names the file."""


class LogWarning(UserWarning):
    """A log was read, but something in it was left out or may mislead; the message names the file."""


@dataclass(frozen=True)
class Log:
    """A logged run: sample times, measured positions and applied torques.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s), finite and strictly increasing.
    q : array_like, shape (N, n)
        Measured joint positions (rad).
    tau : array_like, shape (N, n)
        Torque applied from ``t[i]`` to ``t[i + 1]`` (N·m); the last row's
        torque is not used by an estimator.

    Raises
    ------
    ValueError
        If the shapes disagree, a value is not finite or ``t`` does not
        strictly increase. (:func:`read_log` reports the same problems as a
        :class:`LogError` naming the file, row and column.)
    """

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray

    def __post_init__(self):
        t = np.array(self.t, dtype=float)
        q = np.array(self.q, dtype=float)
        tau = np.array(self.tau, dtype=float)
        if t.ndim != 1 or t.size == 0:
            raise ValueError(f"t must have shape (N,) with N >= 1, got shape {t.shape}")
        N = t.shape[0]
        if q.ndim != 2 or q.shape[0] != N or q.shape[1] == 0:
            raise ValueError(f"q must have shape ({N}, n) to match t, got shape {q.shape}")
        if tau.shape != q.shape:
            raise ValueError(f"tau must have the shape of q {q.shape}, got shape {tau.shape}")
        for name, arr in (("t", t), ("q", q), ("tau", tau)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite")
        if N > 1 and not np.all(np.diff(t) > 0):
            i = int(np.argmax(np.diff(t) <= 0)) + 1
            raise ValueError(f"t must strictly increase, but t[{i}] = {t[i]!r} follows t[{i - 1}] = {t[i - 1]!r}")
        if N > 1 and not np.all(np.diff(t) >= MIN_INTERVAL):
            i = int(np.argmax(np.diff(t) < MIN_INTERVAL)) + 1
            raise ValueError(f"t[{i}] = {t[i]!r} is only {t[i] - t[i - 1]:.3g} s after t[{i - 1}]: rows must be at least "
                             f"{MIN_INTERVAL:g} s apart (the resolution of ROS time); closer ones are one sample")
        for name, arr in (("t", t), ("q", q), ("tau", tau)):
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    @property
    def n_dof(self) -> int:
        """Number of joints ``n``."""
        return self.q.shape[1]

    def __len__(self) -> int:
        return self.t.shape[0]
