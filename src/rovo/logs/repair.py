"""Repair of a log's logging artefacts: stale repeated rows dropped, the controller's tick grid rebuilt.

Two repairs, each optional and each reported:

* **repeated samples** (a row whose position equals the previous row's on
  every joint, :func:`rovo.logs.timing.repeated_rows`) are dropped: the logger
  wrote a stale record, whose timestamp does not belong to its data. The
  row before then spans two ticks, and its torque is taken as held over both
  (as across any dropped sample, :mod:`rovo.observers.whole_log`). A joint at rest on a
  quantised encoder repeats its position legitimately, but all joints at
  once, on the same row, only when the whole arm is at rest, where dropping
  the row loses nothing but a tick;
* **timestamps are snapped to the tick grid** (:func:`rovo.logs.timing.tick_grid`)
  when the grid is regular, every timestamp within a quarter of a period of
  its tick: jitter that small is the logger's (when it stamped the record),
  not the controller's, which ran on its ticks;
* **the tick grid is rebuilt from stamps taken on receipt**
  (:func:`rovo.logs.timing.receipt_grid`) when it is not: a PC that stamps
  each sample when it receives it delays every stamp by a latency that
  varies over up to nearly a period. The robot's period and phase are
  estimated from all the stamps, each sample is given its tick, and the
  stamps are moved onto the grid's lower envelope (the latency removed but
  its least value, common to all and not in the log). Done when the
  delays leave part of every period empty
  (:data:`~rovo.logs.timing.RECEIPT_SPREAD`), so that each stamp's tick is
  unambiguous. A log whose timestamps wander further (a free-running
  controller, whose period itself varies) is left as logged, and the
  report says why.

Both report how far they moved the stamps (median and largest shift).

Row numbers in reports count the input's data rows from 1, as the messages
of :mod:`rovo.logs` do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo.logs.log import Log
from rovo.logs.timing import GRID_FRACTION, MIN_RECEIPT_ROWS, RECEIPT_SPREAD, receipt_grid, repeated_rows, tick_grid

__all__ = ["Repair", "repair_log"]


@dataclass(frozen=True)
class Repair:
    """A repaired log and what was changed.

    Attributes
    ----------
    log : Log
        The repaired log.
    dropped_rows : tuple of int
        Input rows (from 1) dropped as repeated samples.
    snapped : bool
        Whether the timestamps were moved to the tick grid.
    reason : str
        Why the timestamps were or were not snapped.
    period : float
        Nominal period of the grid (s).
    shifted_rows : int
        Rows whose timestamp changed.
    max_shift : float
        Largest timestamp change (s), at input row ``max_shift_row``.
    max_shift_row : int or None
        Input row (from 1) of the largest change.
    median_shift : float
        Median timestamp change (s).
    grid : {"jitter", "receipt", None}
        How the stamps were moved: snapped to a grid of the logger's jitter,
        rebuilt from stamps taken on receipt, or not at all.
    """

    log: Log
    dropped_rows: tuple[int, ...]
    snapped: bool
    reason: str
    period: float
    shifted_rows: int = 0
    max_shift: float = 0.0
    max_shift_row: int | None = None
    median_shift: float = 0.0
    grid: str | None = None

    @property
    def changed(self) -> bool:
        """Whether anything was changed."""
        return bool(self.dropped_rows) or self.shifted_rows > 0

    def changes(self) -> list[str]:
        """One line per change (or one saying there was none)."""
        lines = []
        if self.dropped_rows:
            shown = ", ".join(map(str, self.dropped_rows[:20])) + (", ..." if len(self.dropped_rows) > 20 else "")
            lines.append(f"dropped {len(self.dropped_rows)} repeated sample(s) (rows {shown})")
        moved = (f"median shift {1e6 * self.median_shift:.3g} µs, largest {1e6 * self.max_shift:.3g} µs, "
                 f"row {self.max_shift_row}")
        if self.grid == "receipt":
            lines.append(f"rebuilt the {1e3 * self.period:.6g} ms tick grid from stamps taken on receipt: moved "
                         f"{self.shifted_rows} timestamp(s) onto their ticks ({moved}); {self.reason}")
        elif self.snapped:
            lines.append(f"snapped {self.shifted_rows} timestamp(s) to the {1e3 * self.period:.6g} ms tick grid ({moved})")
        else:
            lines.append(f"timestamps kept: {self.reason}")
        return lines

    def to_json(self) -> dict:
        return {"rows_in": len(self.log) + len(self.dropped_rows), "rows_out": len(self.log),
                "dropped_rows": list(self.dropped_rows), "snapped": self.snapped, "reason": self.reason,
                "period_s": self.period, "grid": self.grid, "shifted_rows": self.shifted_rows,
                "median_shift_s": self.median_shift, "max_shift_s": self.max_shift, "max_shift_row": self.max_shift_row}


def repair_log(log: Log, *, drop_repeats: bool = True, snap: bool = True) -> Repair:
    """Drop repeated samples and put the timestamps back on the tick grid where it can be found (module docstring).

    Parameters
    ----------
    log : Log
        The log as read.
    drop_repeats, snap : bool
        Which repairs to make (``snap``: move the stamps onto the grid,
        of the logger's jitter or rebuilt from stamps taken on receipt).

    Returns
    -------
    Repair

    Raises
    ------
    ValueError
        If fewer than 2 rows would remain.
    """
    if not isinstance(log, Log):
        raise ValueError(f"log must be a rovo.logs.Log, got {type(log).__name__}")
    rows = np.arange(len(log))
    dropped = repeated_rows(log.q) if drop_repeats else np.array([], dtype=int)
    keep = np.setdiff1d(rows, dropped)
    if keep.size < 2:
        raise ValueError(f"only {keep.size} row(s) would remain after dropping {dropped.size} repeated samples")
    t, q, tau = log.t[keep], log.q[keep], log.tau[keep]
    grid = tick_grid(t)
    dropped_rows = tuple(int(i) + 1 for i in dropped)
    if not snap:
        return Repair(Log(t, q, tau), dropped_rows, False, "snapping not asked for", grid.period)
    if grid.regular:
        reason = (f"jitter {1e6 * grid.jitter_rms:.3g} µs RMS, at most {100 * grid.jitter_max / grid.period:.1f} % of "
                  "the period: the logger's")
        return _moved(Log(grid.times(), q, tau), t, keep, dropped_rows, reason, grid.period, "jitter")
    received = receipt_grid(t) if t.size >= MIN_RECEIPT_ROWS else None
    if received is None or received.spread >= RECEIPT_SPREAD:
        found = "" if received is None else (
            f", nor stamps taken on receipt of a regular clock (their delays fill {100 * min(received.spread, 1):.0f} % "
            "of every period)")
        reason = (f"timestamps deviate up to {1e6 * grid.jitter_max:.3g} µs ({100 * grid.jitter_max / grid.period:.0f} % "
                  f"of the {1e3 * grid.period:.6g} ms period) from the nearest tick, more than {GRID_FRACTION:g} of a "
                  f"period: the timing is not a logger's jitter on a regular grid{found}")
        return Repair(Log(t, q, tau), dropped_rows, False, reason, grid.period)
    reason = (f"their delays span {100 * received.spread:.0f} % of a period; the least delay, common to every stamp, "
              "is not in the log and stays")
    return _moved(Log(received.times(), q, tau), t, keep, dropped_rows, reason, received.period, "receipt")


def _moved(log: Log, t, keep, dropped_rows, reason: str, period: float, grid: str) -> Repair:
    """The :class:`Repair` of stamps ``t`` (rows ``keep`` of the input) moved to ``log.t``."""
    shift = np.abs(log.t - t)
    worst = int(np.argmax(shift))
    return Repair(log, dropped_rows, True, reason, period, int(np.sum(shift > 0)), float(shift[worst]),
                  int(keep[worst]) + 1, float(np.median(shift)), grid)
