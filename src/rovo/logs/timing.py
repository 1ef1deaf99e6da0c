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

**Stamps taken on receipt.** A PC that stamps each sample when it receives
it writes :math:`t_i = t_0 + PK_i + d_i`, the delay :math:`d_i \ge d_{min}`
of the transport and the PC's scheduling varying from sample to sample over
up to nearly a period (0.1-1 ms at 1 kHz). The intervals then no longer
round to whole ticks (one tick plus a delay difference of up to 0.9 ms
looks like two), so :func:`receipt_grid` finds the grid from all the stamps
at once:

* the **rate** :math:`f = 1/P` is where the stamps' phases concentrate
  most, the maximum of :math:`R(f) = |\frac1N\sum_i e^{2\pi i f t_i}|`
  (a delay spread :math:`w` over a fraction :math:`u` of the period gives
  :math:`R = \mathrm{sinc}(u)`, 0.11 for :math:`u = 0.9`; stamps with no
  grid give :math:`R \sim N^{-1/2}`), searched within ±10 % of the median
  interval on the first :data:`COARSE_ROWS` rows, then refined on four
  times as many rows at a time (the peak's width is the inverse of the
  span);
* the **phase**: the argument of that sum is the centre of the delays;
  every row's tick is the nearest one to its stamp less the centre, which
  is right for every delay within half a period of the centre, whatever
  the gaps. A row given the tick of a later one (a sample that waited in a
  queue) takes the tick before its successor's, so ticks strictly increase;
* **the delay removed**: the grid is moved onto the lower envelope of the
  stamps, the line :math:`t_0 + PK` through the earliest-received samples
  (the least delay of each of :data:`ENVELOPE_BLOCKS` stretches of the
  log, joined by the Theil-Sen line, the median of the pairwise slopes and
  of the intercepts, so that one odd stamp moves nothing), which refines
  :math:`P` too (a clock-rate difference between the robot and the PC is
  absorbed). The residuals are then the delays above the least one.

The smallest delay :math:`d_{min}` itself, like any offset between the two
clocks, is common to every stamp and not in the log: the rebuilt stamps are
the ticks plus :math:`d_{min}`, which moves no interval.
:attr:`TickGrid.spread` says whether the ticks could be told apart: stamps
without a grid leave their residuals over the whole period.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["GRID_FRACTION", "RECEIPT_SPREAD", "TickGrid", "receipt_grid", "repeated_rows", "tick_grid", "without_repeats"]

#: Largest |timestamp − tick| / period for which a log is said to have a regular grid.
GRID_FRACTION = 0.25
#: Largest :attr:`TickGrid.spread` of receipt stamps whose ticks are told apart (stamps with no grid spread over 0.99).
RECEIPT_SPREAD = 0.95
#: Fewest rows from which :func:`receipt_grid` rebuilds a grid (fewer phases could leave an empty arc by chance).
MIN_RECEIPT_ROWS = 200
#: Rows of the first, coarse search of the rate (:func:`receipt_grid`).
COARSE_ROWS = 4096
#: Stretches of the log whose least delays give the lower envelope.
ENVELOPE_BLOCKS = 32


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
    def spread(self) -> float:
        """Share of a period the middle 99 % of the residuals span (robust to the 1 % of outliers)."""
        lo, hi = np.quantile(self.residual, [0.005, 0.995])
        return float((hi - lo) / self.period)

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
    t, dt = _increasing_times(t)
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


def _increasing_times(t, need: int = 2):
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < need:
        raise ValueError(f"t must have shape (N,) with N >= {need}, got shape {t.shape}")
    dt = np.diff(t)
    if not np.all(dt > 0):
        raise ValueError("t must strictly increase")
    return t, dt


def phase_concentration(x, freqs) -> np.ndarray:
    r""":math:`R(f) = |\frac1N\sum_i e^{2\pi i f x_i}|` of times ``x`` (s) at every frequency of ``freqs`` (Hz)."""
    freqs = np.asarray(freqs, dtype=float)
    out = np.empty(freqs.size)
    for a in range(0, freqs.size, 128):  # 128 frequencies at a time bound the memory
        out[a:a + 128] = np.abs(np.exp(2j * np.pi * np.outer(freqs[a:a + 128], x)).mean(axis=1))
    return out


def receipt_rate(t) -> float:
    """The robot's tick rate (Hz) from stamps taken on receipt: the maximum of :func:`phase_concentration` (module docstring)."""
    t, dt = _increasing_times(t)
    x = t - t[0]
    n = min(x.size, COARSE_ROWS)
    span = x[n - 1]
    f0 = 1.0 / float(np.median(dt))
    freqs = np.arange(0.9 * f0, 1.1 * f0, 0.25 / span)
    f = float(freqs[np.argmax(phase_concentration(x[:n], freqs))])
    while n < x.size:
        previous, n = span, min(4 * n, x.size)
        span = x[n - 1]
        freqs = f + np.arange(-1.0 / previous, 1.0 / previous, 0.125 / span)
        f = float(freqs[np.argmax(phase_concentration(x[:n], freqs))])
    return f


def _ticks_near(x, period: float, centre: float) -> np.ndarray:
    """The tick of every time ``x`` nearest ``x - centre``, made strictly increasing from the end (module docstring)."""
    k = np.rint((x - centre) / period).astype(np.int64)
    rows = np.arange(k.size)
    k = np.minimum.accumulate((k - rows)[::-1])[::-1] + rows  # k[i] <= k[i + 1] - 1
    return k - k[0]


def _lower_envelope(x, ticks, period: float) -> tuple[float, float]:
    """``(period, origin)`` of the Theil-Sen line through the least residual of each stretch (module docstring)."""
    r = x - period * ticks
    blocks = np.array_split(np.arange(x.size), min(ENVELOPE_BLOCKS, x.size // 8))
    low = np.array([b[np.argmin(r[b])] for b in blocks])
    k, y = ticks[low].astype(float), r[low]
    i, j = np.triu_indices(low.size, 1)
    slope = float(np.median((y[j] - y[i]) / (k[j] - k[i])))
    return period + slope, float(np.median(y - slope * k))


def receipt_grid(t) -> TickGrid:
    """The robot's tick grid from stamps taken on receipt, on the lower envelope of the stamps (module docstring).

    Whether the ticks could be told apart is :attr:`TickGrid.spread` below
    :data:`RECEIPT_SPREAD`.

    Raises
    ------
    ValueError
        If ``t`` has fewer than :data:`MIN_RECEIPT_ROWS` entries or does not strictly increase.
    """
    t, _ = _increasing_times(t, MIN_RECEIPT_ROWS)
    x = t - t[0]
    period = 1.0 / receipt_rate(t)
    centre = float(np.angle(np.mean(np.exp(2j * np.pi * x / period)))) * period / (2 * np.pi)
    ticks = _ticks_near(x, period, centre)
    for _ in range(2):  # on the envelope, then once more with the ticks it gives
        period, origin = _lower_envelope(x, ticks, period)
        r = x - origin - period * ticks
        ticks = _ticks_near(x - origin, period, float(np.median(r)))
    period, origin = _lower_envelope(x, ticks, period)
    origin += t[0]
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
