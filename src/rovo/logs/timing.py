r"""The sampling of a log: its controller's tick grid, timestamp jitter, dropped and repeated samples.

A controller samples on a grid of ticks :math:`t^\ast_k = t_0 + kP`. A log of
it can differ from the grid in three ways, each measured here:

* **jitter** — the logger stamps a sample a little off its tick;
* **dropped samples** — ticks with no row, seen as an interval of two or more
  nominal periods;
* **repeated samples** — a row whose position equals the previous row's on
  every joint: the logger wrote a stale record again.

**The grid.** The nominal period starts as the median interval
:math:`P_0` (most intervals are one tick, so the median is one even with
jitter and a few gaps). Each interval is then a whole number of ticks,
:math:`k_i = \max(1, \mathrm{round}(\Delta t_i / P_0))`, the cumulative ticks
:math:`K_i = \sum_{l \le i} k_l` place every row on the grid, and the grid is
fitted by least squares, :math:`t_i \approx t_0 + P K_i`: this refines
:math:`P` to the mean over the whole log (a clock-rate difference between
logger and controller is absorbed too). The residuals
:math:`r_i = t_i - t_0 - PK_i` are the **jitter** (reported as RMS and
maximum). The rounding is right while the jitter stays well below
:math:`P/2`; a log whose residuals reach :data:`GRID_FRACTION` of the period
has no regular grid (a controller whose own period wanders, whose residuals
grow as a random walk, fails here too), and :attr:`TickGrid.regular` says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["GRID_FRACTION", "TickGrid", "repeated_rows", "tick_grid", "without_repeats"]

#: Largest |timestamp − tick| / period for which a log is said to have a regular grid.
GRID_FRACTION = 0.25


@dataclass(frozen=True)
class TickGrid:
    """The tick grid of a log's timestamps (module docstring).

    Attributes
    ----------
    period : float
        Nominal period :math:`P` (s).
    origin : float
        Time of tick 0 :math:`t_0` (s).
    ticks : ndarray of int, shape (N,)
        Tick index :math:`K_i` of every row (``ticks[0] == 0``).
    residual : ndarray, shape (N,)
        :math:`t_i - t_0 - PK_i` (s).
    """

    period: float
    origin: float
    ticks: np.ndarray
    residual: np.ndarray

    @property
    def rate(self) -> float:
        """Nominal rate :math:`1/P` (Hz)."""
        return 1.0 / self.period

    @property
    def jitter_rms(self) -> float:
        """RMS deviation of the timestamps from their ticks (s)."""
        return float(np.sqrt(np.mean(self.residual**2)))

    @property
    def jitter_max(self) -> float:
        """Largest deviation of a timestamp from its tick (s)."""
        return float(np.max(np.abs(self.residual)))

    @property
    def regular(self) -> bool:
        """Whether every timestamp lies within :data:`GRID_FRACTION` of a period of its tick."""
        return self.jitter_max < GRID_FRACTION * self.period

    @property
    def gap_rows(self) -> np.ndarray:
        """Indices ``i`` of the rows that follow a gap (``ticks[i] - ticks[i - 1] >= 2``)."""
        return np.nonzero(np.diff(self.ticks) >= 2)[0] + 1

    @property
    def missing_ticks(self) -> int:
        """Ticks without a row inside the log."""
        return int(np.sum(np.diff(self.ticks) - 1))

    def times(self) -> np.ndarray:
        """The ticks' times :math:`t_0 + PK_i` (s), one per row."""
        return self.origin + self.period * self.ticks


def tick_grid(t) -> TickGrid:
    """Fit the controller's tick grid to timestamps ``t`` (module docstring).

    Raises
    ------
    ValueError
        If ``t`` has fewer than 2 entries or does not strictly increase.
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"t must have shape (N,) with N >= 2, got shape {t.shape}")
    dt = np.diff(t)
    if not np.all(dt > 0):
        raise ValueError("t must strictly increase")
    p0 = float(np.median(dt))
    k = np.maximum(1, np.rint(dt / p0)).astype(np.int64)
    ticks = np.concatenate([[0], np.cumsum(k)])
    if ticks[-1] == 0:
        raise ValueError("t spans no tick")
    # least squares t = origin + period * ticks, centred for accuracy
    K, T = ticks - ticks.mean(), t - t.mean()
    period = float(np.dot(K, T) / np.dot(K, K))
    origin = float(t.mean() - period * ticks.mean())
    return TickGrid(period, origin, ticks, t - origin - period * ticks)


def repeated_rows(q) -> np.ndarray:
    """Indices ``i >= 1`` of rows whose position equals row ``i - 1``'s on every joint (exactly)."""
    q = np.asarray(q, dtype=float)
    return np.nonzero(np.all(q[1:] == q[:-1], axis=1))[0] + 1


def without_repeats(log, need: int = 2, purpose: str = "measure its timing"):
    """``(log without its repeated rows, their indices)``; ``ValueError`` in the log's terms if fewer than ``need`` remain."""
    from rovo.logs.log import Log

    repeated = repeated_rows(log.q)
    left = len(log) - repeated.size
    if left < 2:
        raise ValueError(f"every row after the first repeats its position on every joint ({len(log)} rows): the arm "
                         f"did not move, or its logger wrote one sample again and again; rovo cannot {purpose} "
                         "from it")
    if left < need:
        raise ValueError(f"the log has {left} distinct rows{f' ({repeated.size} repeated ones left out)' if repeated.size else ''}; "
                         f"to {purpose} rovo needs at least {need}: give a longer log")
    return Log(*(np.delete(x, repeated, axis=0) for x in (log.t, log.q, log.tau))), repeated
