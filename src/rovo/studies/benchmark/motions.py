r"""The benchmark's motion: smooth sines, then quintic point-to-point moves with rests, and a collision.

One log holds the three motions of the benchmark one after the other, so one
estimator run scores all three (:attr:`Motion.segments`). Over a log of
duration :math:`D`:

* **sines**, :math:`[0, D/2)`: per joint a sum of three sines of seeded
  frequencies in [0.2, 0.8] Hz and phases, their amplitudes summing to the
  arm's ``amplitude`` (so the excursion stays below it), faded out by a
  quintic envelope over the last fifth of the segment so that the arm is at
  ``center`` at rest when the moves begin;
* **moves**, :math:`[D/2, D)`: two rest-to-rest quintic moves of
  :math:`0.12D` each to seeded targets within ``amplitude`` of ``center``,
  each followed by a rest of :math:`0.13D` — where an arm with dry
  friction sticks;
* **collision**: during the first rest, an unmodelled external torque
  step on every joint (seeded signs) for :math:`0.06D`, applied to the plant
  and absent from the logged torque. It is :math:`H(\text{center})\,a`
  with :math:`a_j = \pm` ``collision_accel`` (5 rad/s²), the torque that
  knocks every joint by the same acceleration there: a torque that is a
  fixed fraction of the limits would throw a light wrist around by radians
  (and one sized by :math:`H_{jj}` alone still does, along the nearly
  singular directions of :math:`H` where two joint axes almost align).

The score windows are the sines after the warm-up of 1 s, the moves without
the collision window, and the collision window itself (from the step on to
0.1 s after it ends).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo.observers.reference import Reference

__all__ = ["Motion", "benchmark_motion", "smoothstep"]


def smoothstep(u):
    """The rest-to-rest quintic :math:`s(u) = 10u^3 - 15u^4 + 6u^5` on [0, 1] and its first two derivatives (per unit u)."""
    u = np.clip(u, 0.0, 1.0)
    s = u**3 * (10 - 15 * u + 6 * u**2)
    ds = 30 * u**2 * (1 - u) ** 2
    dds = 60 * u * (1 - u) * (1 - 2 * u)
    return s, ds, dds


@dataclass(frozen=True)
class Motion:
    """The desired trajectory and the external torque of one benchmark log.

    Attributes
    ----------
    center : ndarray, shape (n,)
        Rest position of the sines (rad).
    amp, freq, phase : ndarray, shape (n, 3)
        The sines (rad, Hz, rad).
    fade : tuple of float
        Start and end of the sines' envelope fade-out (s).
    moves : tuple of (t0, t1, q_from, q_to)
        Rest-to-rest quintic moves (s, s, rad, rad).
    collision : tuple of (t_on, t_off, torque)
        The external torque step (s, s, N·m per joint).
    duration : float
        Length of the log (s).
    """

    center: np.ndarray
    amp: np.ndarray
    freq: np.ndarray
    phase: np.ndarray
    fade: tuple[float, float]
    moves: tuple
    collision: tuple
    duration: float

    def __call__(self, t) -> Reference:
        """The desired motion at times ``t`` (shape ``t.shape + (n,)``)."""
        t = np.asarray(t, dtype=float)[..., None, None]
        w = 2 * np.pi * self.freq
        arg = w * t + self.phase
        S = np.sum(self.amp * np.sin(arg), -1)
        dS = np.sum(self.amp * w * np.cos(arg), -1)
        ddS = -np.sum(self.amp * w**2 * np.sin(arg), -1)
        t = t[..., 0]
        t0, t1 = self.fade
        s, ds, dds = smoothstep((t - t0) / (t1 - t0))
        e, de, dde = 1.0 - s, -ds / (t1 - t0), -dds / (t1 - t0) ** 2
        q = self.center + e * S
        v = de * S + e * dS
        a = dde * S + 2 * de * dS + e * ddS
        for m0, m1, q_from, q_to in self.moves:
            s, ds, dds = smoothstep((t - m0) / (m1 - m0))
            step = np.asarray(q_to) - np.asarray(q_from)
            inside = (t >= m0)
            q = q + np.where(inside, step * s, 0.0)
            v = v + np.where(inside, step * ds / (m1 - m0), 0.0)
            a = a + np.where(inside, step * dds / (m1 - m0) ** 2, 0.0)
        return Reference(q, v, a)

    def disturbance(self, t) -> np.ndarray:
        """The external torque on the plant at times ``t`` (N·m), shape ``t.shape + (n,)``."""
        t = np.asarray(t, dtype=float)[..., None]
        t_on, t_off, torque = self.collision
        return np.where((t >= t_on) & (t < t_off), np.asarray(torque), 0.0)

    @property
    def segments(self) -> dict[str, tuple[float, float]]:
        """Score windows (s): ``"sines"``, ``"moves"`` (without the collision window) and ``"collision"``."""
        t_on, t_off, _ = self.collision
        return {"sines": (1.0, self.moves[0][0]), "moves": (self.moves[0][0], self.duration),
                "collision": (t_on, t_off + 0.1)}

    def window(self, t, name: str) -> np.ndarray:
        """Boolean mask of the times ``t`` inside the score window ``name``."""
        t = np.asarray(t)
        lo, hi = self.segments[name]
        mask = (t >= lo) & (t < hi)
        if name == "moves":
            c_lo, c_hi = self.segments["collision"]
            mask &= ~((t >= c_lo) & (t < c_hi))
        return mask


def benchmark_motion(center, amplitude: float, inertia, *, seed: int, duration: float = 5.0,
                     collision_accel: float = 5.0) -> Motion:
    """The seeded motion of one log (module docstring) around ``center`` (rad) within ``amplitude`` (rad).

    ``inertia`` is :math:`H` at ``center`` (kg·m², ``(n, n)``), which sizes the collision.
    """
    center = np.asarray(center, dtype=float)
    n = center.shape[0]
    rng = np.random.default_rng([int(seed), 7])
    D = float(duration)
    if D < 3.0:
        raise ValueError(f"duration must be >= 3 s (a warm-up of 1 s before the sines are scored), got {duration!r}")
    freq = rng.uniform(0.2, 0.8, (n, 3))
    phase = rng.uniform(0, 2 * np.pi, (n, 3))
    weights = rng.uniform(0.5, 1.0, (n, 3)) / freq  # equal-ish velocity per component
    amp = amplitude * weights / weights.sum(-1, keepdims=True)
    half = 0.5 * D
    fade = (0.8 * half, half)
    target1 = center + amplitude * rng.uniform(0.5, 1.0, n) * rng.choice([-1.0, 1.0], n)
    target2 = center + amplitude * rng.uniform(-0.5, 0.5, n)
    m1 = (half, half + 0.12 * D)
    r1 = m1[1] + 0.13 * D
    m2 = (r1, r1 + 0.12 * D)
    moves = ((m1[0], m1[1], center, target1), (m2[0], m2[1], target1, target2))
    t_on = m1[1] + 0.03 * D
    torque = np.asarray(inertia, dtype=float) @ (collision_accel * rng.choice([-1.0, 1.0], n))
    return Motion(center, amp, freq, phase, fade, moves, (t_on, t_on + 0.06 * D, torque), D)
