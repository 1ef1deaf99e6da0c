r"""Desired trajectories: the quintic test trajectory (3.10), steps, and set-point holding.

A trajectory is a callable ``traj(t) -> Reference`` for an array of times
``t`` (s), returning position, velocity and acceleration shaped ``t.shape + (n,)``
in radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial

from rovo._util.checks import finite_array, positive_scalar
from rovo.observers.reference import Reference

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


@dataclass(frozen=True)
class TruncatedEllipse:
    r"""The Cartesian test path of 5.4.2, truncated by a wall.

    .. math::

        x_v(t) = [c_x + r_x\sin(2\pi ft - \pi/2),\ r_y\cos(2\pi ft - \pi/2),\ \phi_v]

    with :math:`c_x = 0.5`, :math:`r_x = 0.2`, :math:`r_y = 0.5` m,
    :math:`f = 0.1` Hz, :math:`\phi_v = 0`. Where :math:`x_{v1}` reaches
    the wall (0.65 m) it is replaced by a virtual point ``depth`` inside it
    (0.65196 m: 1.96 mm, which gives 19.6 N against a 10⁴ N/m wall) and its
    derivatives by 0. Returns poses ``(x, y, phi)`` in m, m, rad.
    """

    wall: float = 0.65
    depth: float = 0.00196
    center_x: float = 0.5
    radius_x: float = 0.2
    radius_y: float = 0.5
    frequency: float = 0.1
    orientation: float = 0.0

    def in_wall(self, t) -> np.ndarray:
        """Where the virtual trajectory is switched inside the wall."""
        return self.center_x + self.radius_x * np.sin(2 * np.pi * self.frequency * np.asarray(t, dtype=float) - np.pi / 2) >= self.wall

    def __call__(self, t) -> Reference:
        t = np.asarray(t, dtype=float)
        w = 2 * np.pi * self.frequency
        phase = w * t - np.pi / 2
        x = self.center_x + self.radius_x * np.sin(phase)
        y = self.radius_y * np.cos(phase)
        inside = x >= self.wall
        zero = np.zeros_like(t)
        pose = np.stack((np.where(inside, self.wall + self.depth, x), y, zero + self.orientation), -1)
        vel = np.stack((np.where(inside, 0.0, self.radius_x * w * np.cos(phase)), -self.radius_y * w * np.sin(phase), zero), -1)
        acc = np.stack((np.where(inside, 0.0, -self.radius_x * w**2 * np.sin(phase)), -self.radius_y * w**2 * np.cos(phase), zero), -1)
        return Reference(pose, vel, acc)
