r"""The linear servo-actuator of thesis 1.1, (1.4).

.. math::

    m\ddot q + b\dot q = u, \qquad
    \dot x = \begin{bmatrix} 0 & 1 \\ 0 & -b/m \end{bmatrix} x +
             \begin{bmatrix} 0 \\ 1/m \end{bmatrix} u, \quad y = q,

with :math:`x = (q, \dot q)`. (The thesis prints the (2,2) entry as
:math:`c/m`; with its :math:`c = -b` that is :math:`-b/m`.) The thesis gives
no numbers; the defaults are the PUMA joint-2 values of 3.5.1
(:math:`m = i_{m2} + h_2 = 1.166` kg m², :math:`b = f_2 = 4.54` N m s).
As an :class:`ArmModel` it is a one-joint arm with :math:`H = m`,
:math:`C = 0`, :math:`F = b`, :math:`g = 0`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo._util.checks import finite_array
from rovo.models.base import ArmModel
from rovo.models.parameterisation import LinearParameterisation, Parameterised


@dataclass(frozen=True)
class ServoParams:
    """Parameters of the servo (units in the comments)."""

    m: float = 1.166  # kg m^2, inertia
    b: float = 4.54  # N m s/rad, viscous damping
    tau_max: float = np.inf  # N m


class LinearServo(Parameterised, ArmModel):
    """One-joint linear servo; ``theta = (m, b)``, its own coefficients, with regressor ``[a, xi]`` (none unknown)."""

    name = "servo"
    n_dof = 1

    def __init__(self, params: ServoParams = ServoParams()):
        if not (params.m > 0 and params.b >= 0):
            raise ValueError(f"servo needs m > 0 and b >= 0, got m={params.m}, b={params.b}")
        self.params = params
        self.theta = np.array([params.m, params.b])
        self.parameterisation = LinearParameterisation(("m", "b"), self.theta, np.eye(2), nonnegative=("m", "b"))

    def with_theta(self, theta) -> "LinearServo":
        """The same servo with ``theta = (m, b)`` (one parameter set, shape ``(2,)``)."""
        m, b = finite_array(theta, "theta", shape=(2,))
        return LinearServo(ServoParams(float(m), float(b), self.params.tau_max))

    @property
    def A(self) -> np.ndarray:
        """State matrix of (1.4), ``x = (q, qdot)``."""
        return np.array([[0.0, 1.0], [0.0, -self.params.b / self.params.m]])

    @property
    def B(self) -> np.ndarray:
        """Input matrix of (1.4), shape ``(2, 1)``."""
        return np.array([[0.0], [1.0 / self.params.m]])

    @property
    def F(self) -> np.ndarray:
        return np.array([[self.params.b]])

    @property
    def tau_max(self) -> np.ndarray:
        return np.array([self.params.tau_max])

    def H(self, q):
        q = np.asarray(q, dtype=float)
        return np.full(q.shape[:-1] + (1, 1), self.params.m)

    def C(self, q, v):
        shape = np.broadcast_shapes(np.shape(q), np.shape(v))
        return np.zeros(shape[:-1] + (1, 1))

    def g(self, q):
        return np.zeros(np.shape(q))

    def fdyn(self, q, v, tau):
        v, tau = np.asarray(v, dtype=float), np.asarray(tau, dtype=float)
        return (tau - self.params.b * v) / self.params.m + np.zeros(np.shape(q))

    def fdyn_point(self, q, v, tau):
        return [(tau[0] - self.params.b * v[0]) / self.params.m]

    def fdyn_derivatives(self, q, v, tau):
        r"""Jacobians of :math:`\ddot q = (\tau - b\dot q)/m`: ``(0, -b/m, 1/m)``, each ``(..., 1, 1)``."""
        shape = np.broadcast_shapes(np.shape(q), np.shape(v), np.shape(tau))[:-1] + (1, 1)
        m, b = self.params.m, self.params.b
        return np.zeros(shape), np.full(shape, -b / m), np.full(shape, 1.0 / m)

    def coefficient_regressor(self, q, x, a, xi=None):
        """Regressor: ``[a, xi] @ (m, b) = m a + b xi``; shape ``(..., 1, 2)``."""
        a = np.asarray(a, dtype=float)
        xi = np.asarray(x if xi is None else xi, dtype=float)
        a, xi = np.broadcast_arrays(a, xi)
        return np.stack((a, xi), -1)
