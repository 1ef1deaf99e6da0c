r"""Logging artefacts: what a real controller's log does to a clean one.

:func:`add_logging_artefacts` corrupts a :class:`~rovo.logs.Log` the way
logs of real arms are corrupted, and returns the index of the rows it kept
so that the ground truth can be aligned with it (``v_true[kept]``):

* **gaps** — about ``gap_rate`` of the intervals of the returned log span
  2 or 3 ticks (``gap_ticks``): the rows in between were dropped (a missed
  cycle of the logger). An estimator sees a longer interval, and the torque
  of the row before the gap taken as held over all of it;
* **repeated samples** — about ``repeat_rate`` of the rows carry the
  position of the row before (a stale encoder read), with their own time
  and torque;
* **timestamp jitter** — every time is off the instant the sample was taken
  by a Gaussian error of ``jitter`` periods (clipped at ±0.4 period, so
  times keep increasing); the samples themselves were taken on the nominal
  grid. An estimator that divides by the logged interval therefore divides
  by a wrong one.
"""

from __future__ import annotations

import numpy as np

from rovo.logs.log import Log

__all__ = ["add_logging_artefacts"]


def add_logging_artefacts(log: Log, rng: np.random.Generator, *, jitter: float = 0.05, repeat_rate: float = 0.06,
                          gap_rate: float = 0.07, gap_ticks=(2, 3)) -> tuple[Log, np.ndarray]:
    """The corrupted log and the indices of the rows of ``log`` it kept (module docstring).

    Parameters
    ----------
    log : Log
        A clean log on a uniform grid.
    rng : numpy.random.Generator
        Source of every draw (the result depends on it alone).
    jitter : float
        Standard deviation of the timestamp error, in nominal periods (median interval).
    repeat_rate : float
        Probability that a row (after the first) repeats the previous row's position.
    gap_rate : float
        Probability that an interval is a gap of ``gap_ticks`` ticks (chosen uniformly).
    gap_ticks : sequence of int
        Lengths of a gap in ticks, each >= 2.

    Returns
    -------
    (Log, ndarray of int)
    """
    for name, p in (("repeat_rate", repeat_rate), ("gap_rate", gap_rate)):
        if not 0.0 <= p < 1.0:
            raise ValueError(f"{name} must be in [0, 1), got {p!r}")
    if not (np.isfinite(jitter) and jitter >= 0):
        raise ValueError(f"jitter must be finite and >= 0 (periods), got {jitter!r}")
    ticks = np.asarray(gap_ticks, dtype=int)
    if ticks.size == 0 or np.any(ticks < 2):
        raise ValueError(f"gap_ticks must hold lengths >= 2, got {gap_ticks!r}")
    N = log.t.shape[0]
    dt = float(np.median(np.diff(log.t))) if N > 1 else 1.0
    kept, i = [0], 0
    while True:
        i += int(rng.choice(ticks)) if rng.random() < gap_rate else 1
        if i >= N:
            break
        kept.append(i)
    kept = np.asarray(kept)
    q = log.q[kept].copy()
    for k in np.flatnonzero(rng.random(kept.size) < repeat_rate):
        if k > 0:
            q[k] = q[k - 1]
    t = log.t[kept] + dt * np.clip(jitter * rng.standard_normal(kept.size), -0.4, 0.4)
    return Log(t, q, log.tau[kept].copy()), kept
