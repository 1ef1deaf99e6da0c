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
  increases;
* **receipt latency**: every timestamp is also delayed by a latency drawn
  uniformly in ``latency`` (periods), as when a PC stamps each sample when
  it receives it rather than when the robot took it
  (:func:`receipt_stamped`: no jitter, a latency in seconds).

The first row is always logged and never a repeat. The truth (each row's
tick, which rows are repeats) comes back with the log, so a test can check
what an inspection or a repair finds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo.logs.log import Log
from rovo.logs.timing import tick_grid

__all__ = ["ArtefactLog", "add_logging_artefacts", "receipt_stamped"]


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
    tick_times : ndarray, shape (M,)
        The true time of each row's tick (the clean log's timestamp of ``ticks[i]``).
    """

    log: Log
    ticks: np.ndarray
    source: np.ndarray
    repeated: np.ndarray
    period: float
    tick_times: np.ndarray | None = None

    @property
    def gaps(self) -> int:
        """Intervals of two or more ticks."""
        return int(np.sum(np.diff(self.ticks) >= 2))


def add_logging_artefacts(log: Log, rng, *, jitter: float = 0.05, repeat_fraction: float = 0.06,
                          gap_fraction: float = 0.07, gap_ticks=(2, 3), latency=(0.0, 0.0)) -> ArtefactLog:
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
    latency : (float, float)
        Smallest and largest receipt latency, in periods (0 <= lo <= hi).

    Returns
    -------
    ArtefactLog

    Raises
    ------
    ValueError
        For a log that is not on a regular grid, bad fractions, or a jitter
        and latency that let time go backwards.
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
    late = _latency_range(latency)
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
    if late[1] > 0:  # drawn only when asked for, so that the logs of a seed without latency stay as they were
        noise = noise + rng.uniform(late[0], late[1], ticks.size) * grid.period
    t = log.t[ticks] + noise
    if not np.all(np.diff(t) > 0):
        raise ValueError(f"jitter {jitter!r} and latency {latency!r} (periods) let a timestamp come before the previous one: "
                         "keep the latency's spread plus the jitter below a period")
    return ArtefactLog(Log(t, log.q[source], log.tau[source]), ticks, source, repeated, grid.period, log.t[ticks])


def _latency_range(latency) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in latency)
    except (TypeError, ValueError):
        raise ValueError(f"latency must be (lo, hi) in periods, got {latency!r}") from None
    if not (np.isfinite(hi) and 0 <= lo <= hi):
        raise ValueError(f"latency must be (lo, hi) with 0 <= lo <= hi (periods), got {latency!r}")
    return lo, hi


def receipt_stamped(log: Log, rng, *, latency=(1e-4, 1e-3), repeat_fraction: float = 0.06, gap_fraction: float = 0.07,
                    gap_ticks=(2, 3)) -> ArtefactLog:
    """The log a PC would write of ``log`` by stamping every sample when it receives it (module docstring).

    Every row is stamped at its tick plus a latency drawn uniformly in
    ``latency`` (s); ``repeat_fraction`` of the rows repeat the previous
    row's record (the PC read the same robot sample twice) and
    ``gap_fraction`` of the intervals span ``gap_ticks`` ticks (samples the
    PC missed). There is no other jitter: the robot's clock is regular.
    The defaults are those of a 1 kHz arm read over a network (latency
    0.1-1 ms, 6 % repeats, 7 % gaps of 2-3 ticks).
    """
    if not isinstance(log, Log):
        raise ValueError(f"log must be a rovo.logs.Log, got {type(log).__name__}")
    lo, hi = _latency_range(latency)
    period = tick_grid(log.t).period
    return add_logging_artefacts(log, rng, jitter=0.0, repeat_fraction=repeat_fraction, gap_fraction=gap_fraction,
                                 gap_ticks=gap_ticks, latency=(lo / period, hi / period))
