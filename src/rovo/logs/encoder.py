r"""What a log's positions say about the sensor: the encoder step and the noise σ.

A position log is :math:`q_m = Q_s(q + w)`: the true motion :math:`q`, white
sensor noise :math:`w \sim N(0, \sigma^2)`, and an encoder's quantisation
:math:`Q_s(x) = s\,\mathrm{round}(x/s)` (or none). Both are estimated from
the log alone, per joint.

**Encoder step** :math:`s`. Every logged value lies on the lattice
:math:`c + s\mathbb{Z}`, whatever the noise or motion. The candidate is the
smallest non-zero gap between distinct logged values (a joint that moves
over many counts visits neighbouring counts); it is accepted when at least
:data:`LATTICE_SHARE` of the distinct values sit within
:data:`LATTICE_TOL` of a step of the lattice through the smallest one (a
gcd test: a continuous value passes it only by chance, with probability
:math:`2\cdot` ``LATTICE_TOL``), and then refined by least squares on the
lattice indices. A log written with a fixed number of decimals has the
print resolution as its step, which is the quantisation it carries.

**Through a text file's rounding.** A CSV written with a number of
significant digits (``%.10g``, ``%.6g``) holds :math:`\mathrm{round}_N(c +
ks)`: each value is off the lattice by up to half a unit of its last digit,
:math:`\epsilon_i = \tfrac12 10^{\lfloor\log_{10}|x_i|\rfloor - N + 1}`
(5e-10 rad at 3 rad for ``%.10g``), and so is the smallest gap, off the step
by up to :math:`2\epsilon` — over the thousands of counts of a 12-bit
encoder this misplaces the far values by more than :data:`LATTICE_TOL`.
When the values fail the test above and are decimal numbers of at most 15
significant digits (:func:`printed_digits`, :math:`N`), the test is made
again with the step refined first, from the whole span over the whole count
(:math:`s = (u_{max} - u_{min})/\sum_j m_j`, the gaps :math:`g_j` between
distinct values being :math:`m_j = \mathrm{round}(g_j/g_{min})` steps each),
and each value's own :math:`\epsilon_i/s` added to its tolerance; the step
is then fitted by least squares with its offset. Where
:math:`\epsilon_i` reaches :data:`ROUNDING_LIMIT` of a step the print is too
coarse to show the encoder, and the print resolution is what is found.

**Noise σ.** The :math:`k`-th difference
:math:`\nabla^k q_{m,i} = \sum_l (-1)^l\binom{k}{l} q_{m,i-l}` cancels any
polynomial motion of degree below :math:`k` and leaves of a smooth motion
only :math:`q^{(k)}\Delta^k`, which falls fast with :math:`k` at a control
rate, while white noise of variance :math:`\sigma^2` becomes
:math:`\nabla^k w` of variance :math:`\binom{2k}{k}\sigma^2`. The estimate
is the mean square of the differences within :data:`CUT` robust scales of
their median :math:`m`,

.. math::

    \hat\sigma_k^2 = \frac{\overline{(\nabla^k q_m)^2}\,\big|_{|\nabla^k q_m - m| \le 5\cdot 1.4826\,\mathrm{MAD}}}
                           {\binom{2k}{k}} ,

the robust scale (median absolute deviation, as in Donoho and Johnstone's
estimate of the noise from the finest-scale detail) only setting the cut:
the differences that span a dropped sample or a glitch fall outside it,
where they would dominate a plain mean square, while a Gaussian loses only
2e-5 of its variance beyond five σ. The MAD alone is not used because on a
quantised log the differences are whole multiples of the step, and so is
their MAD (a bias of up to half a step); the mean square of quantised values
is what Sheppard's correction below applies to. The order starts at 2 and
rises while the estimate still falls by more than 5 % (motion leaking in),
up to :data:`MAX_ORDER`.

This is the σ of the whole measurement error. Quantisation adds to it,
roughly as independent uniform noise of variance :math:`s^2/12` (Sheppard's
correction) once the input moves over several steps between samples or the
noise dithers it (:math:`\sigma \gtrsim s/2`); the sensor's own σ is then
:math:`\sqrt{\hat\sigma^2 - s^2/12}`. Below :math:`s/2` the error is set by
the quantiser, not by the noise, and σ is reported as *not resolved*.
The differences assume equal spacing: a difference across a dropped sample
carries the motion's lower derivatives (:math:`\dot q\Delta` for an uneven
second difference, far above the noise), so only the differences over
consecutive ticks are taken (``ticks``); repeated (stale) rows are removed
first (:func:`rovo.logs.timing.repeated_rows`), since each one zeroes a difference,
and leave a gap of their own.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np

__all__ = ["LATTICE_SHARE", "LATTICE_TOL", "MAX_ORDER", "PositionNoise", "difference_sigma", "encoder_step",
           "position_noise", "printed_digits"]

LATTICE_TOL = 1e-3  # |index - round(index)| of a value on the lattice, in steps
LATTICE_SHARE = 0.99  # distinct values that must lie on it
MAX_COUNTS = 1e10  # lattices finer than range / 1e10 are below double precision
MAX_ORDER = 5
#: Fewest rows whose noise can be measured (a difference of the highest order, with a few of them to average).
MIN_ROWS = MAX_ORDER + 3
MAD_SCALE = 1.482602218505602  # 1 / Phi^-1(3/4): MAD -> sigma of a Gaussian
CUT = 5.0  # differences beyond CUT robust scales are outliers (a Gaussian loses 2e-5 of its variance there)
ROUNDING_LIMIT = 0.1  # largest print rounding (steps) through which a lattice is still tested
DIGIT_SAMPLE = 2000  # distinct values whose significant digits are counted (printed_digits)


def encoder_step(x) -> float | None:
    """The quantisation step of one joint's logged positions, or ``None`` if they are not quantised (module docstring).

    Values that miss the lattice by a text file's rounding are tested again
    with that rounding allowed for (module docstring, :func:`printed_digits`).
    """
    x = np.asarray(x, dtype=float)
    u = np.unique(x)
    if u.size < 3:
        return None
    span = float(u[-1] - u[0])
    gaps = np.diff(u)
    gaps = gaps[gaps > 1e-12 * max(span, float(np.max(np.abs(u))))]
    if gaps.size == 0:
        return None
    s = float(gaps.min())
    if span / s > MAX_COUNTS:
        return None
    index = (u - u[0]) / s
    whole = np.rint(index)
    on = np.abs(index - whole) < LATTICE_TOL
    if np.mean(on) >= LATTICE_SHARE:
        w = whole[on]
        return float(np.dot(w, u[on] - u[0]) / np.dot(w, w))
    digits = printed_digits(u)
    return None if digits is None else rounded_lattice_step(u, gaps, digits)


def printed_digits(values) -> int | None:
    """The significant digits the values were printed with (the most any of them needs), or ``None`` beyond 15.

    A value needs ``d`` digits when ``float(f"{v:.{d}g}") == v``; doubles that
    were not printed need 16 or 17. Counted on at most
    :data:`DIGIT_SAMPLE` of the values, evenly spread.
    """
    v = np.asarray(values, dtype=float).ravel()
    v = v[v != 0]
    if v.size == 0:
        return None
    v = v[np.linspace(0, v.size - 1, min(v.size, DIGIT_SAMPLE)).astype(int)].tolist()
    for d in range(1, 16):
        v = [x for x in v if float(f"{x:.{d}g}") != x]
        if not v:
            return d
    return None


def rounded_lattice_step(u, gaps, digits: int) -> float | None:
    r"""The lattice step of distinct values ``u`` printed with ``digits`` significant digits, or ``None`` (module docstring)."""
    half_ulp = 0.5 * 10.0 ** (np.floor(np.log10(np.maximum(np.abs(u), 1e-300))) - digits + 1)
    counts = np.rint(gaps / gaps.min())
    s = float((u[-1] - u[0]) / counts.sum())  # the span over the whole count: the rounding of two values only
    if np.max(half_ulp) > ROUNDING_LIMIT * s:
        return None
    index = (u - u[0]) / s
    whole = np.rint(index)
    on = np.abs(index - whole) <= LATTICE_TOL + (half_ulp + half_ulp[0]) / s
    if np.mean(on) < LATTICE_SHARE:
        return None
    w, y = whole[on], u[on]
    w_c = w - w.mean()
    return float(np.dot(w_c, y - y.mean()) / np.dot(w_c, w_c))


def difference_sigma(x, order: int, step: float = 0.0, ticks=None) -> float:
    r"""The noise σ of one joint from its ``order``-th difference (module docstring).

    :math:`\sqrt{\overline{d^2}/\binom{2k}{k}}` over the differences within
    :data:`CUT` robust scales of their median, the robust scale being
    1.4826 MAD (at least one encoder ``step``). With ``ticks`` (the tick of
    each row, :func:`rovo.logs.timing.tick_grid`) only the differences over
    consecutive ticks are used.
    """
    d = np.diff(np.asarray(x, dtype=float), n=order)
    if ticks is not None:
        ticks = np.asarray(ticks)
        d = d[ticks[order:] - ticks[:-order] == order]
    if d.size == 0:
        raise ValueError(f"need more than {order} samples for a difference of order {order}")
    centre = np.median(d)
    scale = max(MAD_SCALE * float(np.median(np.abs(d - centre))), step)
    kept = d[np.abs(d - centre) <= CUT * scale] if scale > 0 else d
    return float(np.sqrt(np.mean(kept**2) / comb(2 * order, order)))


@dataclass(frozen=True)
class PositionNoise:
    """Per-joint encoder step and noise of a log's positions (module docstring).

    Attributes
    ----------
    step : ndarray, shape (n,)
        Encoder step (rad), ``nan`` where the positions are not quantised.
    sigma_total : ndarray, shape (n,)
        σ of the whole measurement error, quantisation included (rad).
    sigma : ndarray, shape (n,)
        The sensor noise σ with the quantisation's :math:`s^2/12` removed (rad).
    resolved : ndarray of bool, shape (n,)
        False where σ is below half a step (set by the quantiser, not measured).
    order : ndarray of int, shape (n,)
        Difference order used.
    """

    step: np.ndarray
    sigma_total: np.ndarray
    sigma: np.ndarray
    resolved: np.ndarray
    order: np.ndarray


def position_noise(q, ticks=None) -> PositionNoise:
    """Encoder step and noise σ of every joint of positions ``q`` (N, n) (module docstring).

    ``ticks`` (the tick of each row, :func:`rovo.logs.timing.tick_grid`) restricts
    the differences to runs of consecutive ticks, as they must be where
    samples were dropped.
    """
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[0] < MIN_ROWS:
        raise ValueError(f"q must have shape (N, n) with N >= {MIN_ROWS}, got shape {q.shape}")
    steps, totals, orders = [], [], []
    for x in q.T:
        steps.append(np.nan if (s := encoder_step(x)) is None else s)
        s = 0.0 if np.isnan(steps[-1]) else steps[-1]
        k, sig = 2, difference_sigma(x, 2, s, ticks)
        while k < MAX_ORDER:
            nxt = difference_sigma(x, k + 1, s, ticks)
            if nxt >= 0.95 * sig:
                break
            k, sig = k + 1, nxt
        totals.append(sig)
        orders.append(k)
    step, total = np.array(steps), np.array(totals)
    quant = np.where(np.isnan(step), 0.0, step)
    sigma = np.sqrt(np.maximum(total**2 - quant**2 / 12.0, 0.0))
    resolved = np.isnan(step) | (sigma >= quant / 2)
    return PositionNoise(step, total, sigma, resolved, np.array(orders))
