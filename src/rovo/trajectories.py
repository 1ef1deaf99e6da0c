r"""Desired trajectories: the quintic test trajectory (3.10), steps, and set-point holding.

A trajectory is a callable ``traj(t) -> Reference`` for an array of times
``t`` (s), returning position, velocity and acceleration shaped ``t.shape + (n,)``
in radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial

from ._checks import finite_array, positive_scalar
from .control.reference import Reference

# (3.10): coefficients in degrees, lowest power first, for 0 <= t <= 3 s.
QUINTIC_DEG = (
    Polynomial([90.0, 0.0, 0.1333, -33.51, 16.74, -2.232]),
    Polynomial([0.0, 0.0, 0.0, 44.44, -22.22, 2.963]),
)


@dataclass(frozen=True)
class MirroredPolynomial:
    r"""Polynomials :math:`p_j(t)` on :math:`[0, T]` mirrored as :math:`p_j(2T - t)` on :math:`(T, 2T]`.

    This is the shape of (3.10) with :math:`T = 3` s and
    :math:`\zeta = 6 - t`; the motion returns to its start at :math:`2T` and
    rests there afterwards. ``polys`` are in degrees of ``t`` in seconds.
    """

    polys: tuple[Polynomial, ...]
    half_period: float = 3.0

    def __call__(self, t) -> Reference:
        t = np.asarray(t, dtype=float)
        T = self.half_period
        mirrored = t > T
        s = np.clip(np.where(mirrored, 2 * T - t, t), 0.0, T)
        sign = np.where(mirrored, -1.0, 1.0)  # d/dt of (2T - t) is -1
        moving = (t >= 0) & (t <= 2 * T)
        q = np.stack([p(s) for p in self.polys], -1)
        v = np.stack([p.deriv(1)(s) * sign * moving for p in self.polys], -1)
        a = np.stack([p.deriv(2)(s) * moving for p in self.polys], -1)
        return Reference(np.deg2rad(q), np.deg2rad(v), np.deg2rad(a))


def quintic_test_trajectory() -> MirroredPolynomial:
    """The PUMA test trajectory (3.10): joint 1 90° → 0° → 90°, joint 2 0° → 120° → 0° over 6 s."""
    return MirroredPolynomial(QUINTIC_DEG, 3.0)


@dataclass(frozen=True)
class Step:
    """A constant set point ``q_d`` (rad) from t = 0 on."""

    q_d: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "q_d", finite_array(self.q_d, "q_d"))

    def __call__(self, t) -> Reference:
        t = np.asarray(t, dtype=float)
        q = np.broadcast_to(self.q_d, t.shape + self.q_d.shape[-1:]).copy()
        return Reference(q, np.zeros_like(q), np.zeros_like(q))


@dataclass(frozen=True)
class HeldSetPoints:
    """``trajectory`` sampled every ``period`` s and held in between (3.5.2's 12 ms set points)."""

    trajectory: object
    period: float = 0.012

    def __post_init__(self):
        positive_scalar(self.period, "period")

    def __call__(self, t) -> Reference:
        t = np.asarray(t, dtype=float)
        # the small offset keeps t = k * period on sample k despite rounding
        return self.trajectory(np.floor(t / self.period + 1e-9) * self.period)
