"""Logging artefacts added to a clean log, so that inspection, repair and estimators can be tried on them.

A real logger does not record a controller's samples perfectly. From a log
on the controller's tick grid (one row per tick, as :func:`rovo.simulate` or
:func:`rovo.identification.synthesize_logs` write it),
:func:`add_logging_artefacts` makes the log such a logger would write:

* **gaps**: after a row, with probability ``gap_fraction``, the next one or
  more ticks are not logged (an interval of ``gap_ticks`` ticks, drawn
  uniformly);
* **repeats**: a logged row is, with probability ``repeat_fraction``, the
  previous logged row's record again (position and torque), stamped at its
  own tick — stale data;
* **jitter**: every timestamp is its tick plus Gaussian noise of standard
  deviation ``jitter`` periods, clipped to ±0.45 periods so that time still
  increases.

The first row is always logged and never a repeat. The truth (each row's
tick, which rows are repeats) comes back with the log, so a test can check
what an inspection or a repair finds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo.logs.log import Log
from rovo.logs.timing import tick_grid

__all__ = ["ArtefactLog", "add_logging_artefacts"]


@dataclass(frozen=True)
class ArtefactLog:
    """A log with logging artefacts and their truth.

    Attributes
    ----------
    log : Log
        What the logger wrote.
    ticks : ndarray of int, shape (M,)
        Tick (row of the clean log) each row was stamped at.
    source : ndarray of int, shape (M,)
        Row of the clean log whose data each row holds: ``ticks[i]``, except
        for a repeat, which holds the previous logged row's.
    repeated : ndarray of bool, shape (M,)
        Rows that repeat the previous row's record.
    period : float
        The clean log's period (s).
    """

    log: Log
    ticks: np.ndarray
    source: np.ndarray
    repeated: np.ndarray
    period: float

    @property
    def gaps(self) -> int:
        """Intervals of two or more ticks."""
        return int(np.sum(np.diff(self.ticks) >= 2))


def add_logging_artefacts(log: Log, rng, *, jitter: float = 0.05, repeat_fraction: float = 0.06,
                          gap_fraction: float = 0.07, gap_ticks=(2, 3)) -> ArtefactLog:
    """The log a faulty logger would write of ``log`` (module docstring).

    Parameters
    ----------
    log : Log
        A clean log on a regular grid (one row per tick).
    rng : numpy.random.Generator or int
        Random generator (or its seed).
    jitter : float
        Timestamp noise σ, in periods (>= 0).
    repeat_fraction : float
        Probability that a logged row repeats the previous one, in [0, 1).
    gap_fraction : float
        Probability that an interval is a gap, in [0, 1).
    gap_ticks : (int, int)
        Smallest and largest length of a gap, in ticks (2 <= lo <= hi).

    Returns
    -------
    ArtefactLog

    Raises
    ------
    ValueError
        For a log that is not on a regular grid or bad fractions.
    """
    if not isinstance(log, Log):
        raise ValueError(f"log must be a rovo.logs.Log, got {type(log).__name__}")
    rng = np.random.default_rng(rng)
    for name, value in (("repeat_fraction", repeat_fraction), ("gap_fraction", gap_fraction)):
        if not (0 <= value < 1):
            raise ValueError(f"{name} must be in [0, 1), got {value!r}")
    if not (np.isfinite(jitter) and jitter >= 0):
        raise ValueError(f"jitter must be finite and >= 0 (periods), got {jitter!r}")
    lo, hi = (int(x) for x in gap_ticks)
    if not 2 <= lo <= hi:
        raise ValueError(f"gap_ticks must be (lo, hi) with 2 <= lo <= hi, got {gap_ticks!r}")
    grid = tick_grid(log.t)
    if grid.missing_ticks or grid.jitter_max > 1e-6 * grid.period:
        raise ValueError("log must be on a regular grid, one row per tick")
    ticks = [0]
    while True:
        step = int(rng.integers(lo, hi + 1)) if rng.random() < gap_fraction else 1
        if ticks[-1] + step >= len(log):
            break
        ticks.append(ticks[-1] + step)
    ticks = np.array(ticks)
    repeated = np.concatenate([[False], rng.random(ticks.size - 1) < repeat_fraction])
    source = ticks.copy()
    for i in np.nonzero(repeated)[0]:
        source[i] = source[i - 1]
    noise = np.clip(jitter * rng.standard_normal(ticks.size), -0.45, 0.45) * grid.period
    t = log.t[ticks] + noise
    return ArtefactLog(Log(t, log.q[source], log.tau[source]), ticks, source, repeated, grid.period)
