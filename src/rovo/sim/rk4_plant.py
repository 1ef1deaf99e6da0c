r"""The simulator's own plant: the model integrated by fixed-step RK4 with the torque held over each period (SPEC 0)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovo.models.base import ArmModel
from rovo.sim.environment import contact_torque

__all__ = ["RK4Plant"]


@dataclass
class RK4Plant:
    r"""The "true" robot: fixed-step RK4 of the model with the torque held over each period.

    Parameters
    ----------
    model : ArmModel
        Dynamics integrated (may differ from the controller's model).
    substeps : int
        RK4 steps per sampling period (at least 8, SPEC 0; more where a
        contact is stiff). Where the arm's friction is stiffer still, more
        are taken: at least :math:`\Delta\rho(H^{-1}F)` (the model's
        ``damping_rate``), so that every step's :math:`h\rho \le 1`, well
        inside RK4's stability limit of about 2.8 (a damped light wrist, such
        as the xArm7's, needs 59 at 4 ms).
    environment : object, optional
        A contact (e.g. :class:`~rovo.sim.environment.Wall`); its force enters as
        :math:`-J^T F_{ext}` (the model needs kinematics).
    """

    model: ArmModel
    substeps: int = 8
    environment: object = None

    def __post_init__(self):
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"substeps must be a positive integer, got {self.substeps!r}")
        self._damping_rate = _damping_rate(self.model)

    def steps(self, dt: float) -> int:
        """RK4 steps over a period ``dt``: ``substeps``, or more where the friction is stiff (class notes)."""
        return max(int(self.substeps), math.ceil(dt * self._damping_rate))

    def advance(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float):
        r"""State after ``dt`` seconds under constant ``tau``: ``(q, v)``.

        Each sub-step of length :math:`h` is the classical RK4 step of
        :math:`\dot q = v`, :math:`\dot v = \ddot q(q, v, \tau)` (3.1), its
        weighted sums taken as :math:`k_1 + k_4 + 2(k_2 + k_3)` and every
        :math:`y + ck` formed in place on the product (:func:`_step`).
        """
        n_steps = self.steps(dt)
        h = dt / n_steps
        half, sixth = 0.5 * h, h / 6.0
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        if q.shape != v.shape:
            q, v = np.broadcast_arrays(q, v)
        f = self.model.fdyn
        if self.environment is not None:
            model, env = self.model, self.environment

            def f(q, v, tau):
                return model.fdyn(q, v, tau - contact_torque(model, env, q))
        for _ in range(n_steps):
            a1 = f(q, v, tau)
            v2 = _step(v, half, a1)
            a2 = f(_step(q, half, v), v2, tau)
            v3 = _step(v, half, a2)
            a3 = f(_step(q, half, v2), v3, tau)
            v4 = _step(v, h, a3)
            a4 = f(_step(q, h, v3), v4, tau)
            q = _step(q, sixth, _rk4_sum(v, v2, v3, v4))
            v = _step(v, sixth, _rk4_sum(a1, a2, a3, a4))
        return q, v


def _damping_rate(model: ArmModel) -> float:
    """The model's ``damping_rate`` (1/s); 0 for a model with batched parameters, which has no single one."""
    try:
        return model.damping_rate
    except ValueError:  # F of a batched-parameter model
        return 0.0


def _step(y: np.ndarray, c: float, k: np.ndarray) -> np.ndarray:
    """:math:`y + ck` as a new array, added in place to the product (``k`` has at least ``y``'s shape)."""
    out = c * k
    out += y
    return out


def _rk4_sum(k1: np.ndarray, k2: np.ndarray, k3: np.ndarray, k4: np.ndarray) -> np.ndarray:
    """:math:`k_1 + 2k_2 + 2k_3 + k_4` as a new array, formed in place."""
    out = k2 + k3
    out *= 2.0
    out += k1
    out += k4
    return out
