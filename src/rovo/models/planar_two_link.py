r"""The planar two-joint arm family shared by 2.2, 3.5.1 and 4.4.1.

The two-link point-mass arm of 2.2, the PUMA-560 joints 2–3 of 3.5.1 and the
same PUMA subset with an unknown payload of 4.4.1 all have the structure

.. math::

    H(q) = \begin{bmatrix} \alpha + 2\beta c_2 & \delta + \beta c_2 \\
                           \delta + \beta c_2 & \varepsilon \end{bmatrix},\quad
    C(q, \dot q) = \beta s_2 \begin{bmatrix} -\dot q_2 & -(\dot q_1 + \dot q_2) \\
                                              \dot q_1 & 0 \end{bmatrix},

:math:`F = \mathrm{diag}(f_1, f_2)`,
:math:`g(q) = [\gamma_1 c_1 + \gamma_2 c_{12},\ \gamma_2 c_{12}]^T`, in eight
lumped coefficients :math:`c = (\alpha, \beta, \delta, \varepsilon, f_1, f_2,
\gamma_1, \gamma_2)`. Each thesis model is this family with a
:class:`~rovo.models.parameterisation.LinearParameterisation` from its own
physical parameters to :math:`c`.

The dynamics are written once, component by component, over an injected
``cos``/``sin``: with numpy they run on batches of any shape, with
:mod:`math` on one sample at the speed a control loop needs.
"""

from __future__ import annotations

import math

import numpy as np

from .._checks import finite_array
from .base import ArmModel
from .parameterisation import LinearParameterisation, Parameterised

COEFFICIENTS = ("alpha", "beta", "delta", "epsilon", "f1", "f2", "gamma1", "gamma2")


def _fdyn_components(c, q1, q2, v1, v2, t1, t2, cos, sin):
    """Forward dynamics by the closed-form 2x2 inverse; works on floats or arrays."""
    alpha, beta, delta, epsilon, f1, f2, gamma1, gamma2 = c
    c2 = cos(q2)
    bs2 = beta * sin(q2)
    gc12 = gamma2 * cos(q1 + q2)
    h11 = alpha + 2.0 * beta * c2
    h12 = delta + beta * c2
    r1 = t1 + bs2 * (v2 * v1 + (v1 + v2) * v2) - f1 * v1 - gamma1 * cos(q1) - gc12
    r2 = t2 - bs2 * v1 * v1 - f2 * v2 - gc12
    det = h11 * epsilon - h12 * h12
    return (epsilon * r1 - h12 * r2) / det, (h11 * r2 - h12 * r1) / det


class PlanarTwoLink(Parameterised, ArmModel):
    """A planar two-joint arm given by a linear parameterisation of its coefficients.

    Parameters
    ----------
    name : str
        Registry name.
    parameterisation : LinearParameterisation
        Physical parameters and their map to the eight coefficients
        ``COEFFICIENTS``.
    tau_max : array_like, shape (2,)
        Torque limits in N·m (``inf`` where the source gives none).
    theta : array_like, optional
        Parameter values to use instead of the nominal ones (e.g. an adaptive
        estimate); may be batched, ``(..., p)``.
    q_reference : array_like, shape (2,), optional
        The arm's representative configuration (rad), default 0
        (:attr:`~rovo.models.base.ArmModel.q_reference`).
    """

    n_dof = 2

    def __init__(self, name: str, parameterisation: LinearParameterisation, tau_max, theta=None, q_reference=None):
        if parameterisation.matrix.shape[0] != len(COEFFICIENTS):
            raise ValueError(f"parameterisation must map to {len(COEFFICIENTS)} coefficients {COEFFICIENTS}")
        self.name = name
        self.parameterisation = parameterisation
        self.theta = parameterisation.theta if theta is None else np.asarray(theta, dtype=float)
        self._c = tuple(np.moveaxis(parameterisation.coefficients(self.theta), -1, 0))
        self._c_point = tuple(float(x) for x in self._c) if self.theta.ndim == 1 else None
        self._tau_max = np.asarray(tau_max, dtype=float)
        self._q_reference = np.zeros(2) if q_reference is None else finite_array(q_reference, "q_reference", shape=(2,))

    # -- parameters -----------------------------------------------------------------
    def with_theta(self, theta) -> "PlanarTwoLink":
        """The same arm with parameters ``theta`` (shape ``(p,)`` or batched ``(..., p)``)."""
        return PlanarTwoLink(self.name, self.parameterisation, self._tau_max, theta, self._q_reference)

    @property
    def q_reference(self) -> np.ndarray:
        """The configuration given at construction (rad), default 0."""
        return self._q_reference

    @property
    def coefficients(self) -> dict[str, np.ndarray]:
        """The eight lumped coefficients, by name."""
        return dict(zip(COEFFICIENTS, self._c))

    # -- dynamics -------------------------------------------------------------------
    @property
    def F(self) -> np.ndarray:
        if self.theta.ndim != 1:
            raise ValueError("F of a batched-parameter model is batched; use bias()")
        return np.diag([float(self._c[4]), float(self._c[5])])

    @property
    def tau_max(self) -> np.ndarray:
        return self._tau_max

    def H(self, q):
        q = np.asarray(q, dtype=float)
        alpha, beta, delta, epsilon = self._c[:4]
        c2 = np.cos(q[..., 1])
        h11 = alpha + 2.0 * beta * c2
        h12 = delta + beta * c2
        h22 = np.broadcast_to(epsilon, h12.shape)
        return np.stack((np.stack((h11, h12), -1), np.stack((h12, h22), -1)), -2)

    def C(self, q, v):
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        bs2 = self._c[1] * np.sin(q[..., 1])
        v1, v2 = v[..., 0], v[..., 1]
        zero = np.zeros(np.broadcast_shapes(bs2.shape, v1.shape))
        return bs2[..., None, None] * np.stack(
            (np.stack((-v2 + zero, -(v1 + v2) + zero), -1), np.stack((v1 + zero, zero), -1)), -2
        )

    def g(self, q):
        q = np.asarray(q, dtype=float)
        gc12 = self._c[7] * np.cos(q[..., 0] + q[..., 1])
        return np.stack((self._c[6] * np.cos(q[..., 0]) + gc12, gc12), -1)

    def bias(self, q, v):
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        friction = np.stack((self._c[4] * v[..., 0], self._c[5] * v[..., 1]), -1)
        c_v = np.einsum("...ij,...j->...i", self.C(q, v), v)
        return c_v + friction + self.g(q)

    def fdyn(self, q, v, tau):
        q, v, tau = (np.asarray(x, dtype=float) for x in (q, v, tau))
        a1, a2 = _fdyn_components(
            self._c, q[..., 0], q[..., 1], v[..., 0], v[..., 1], tau[..., 0], tau[..., 1], np.cos, np.sin
        )
        return np.stack((a1, a2), -1)

    def fdyn_point(self, q, v, tau):
        if self._c_point is None:
            return super().fdyn_point(q, v, tau)
        return list(_fdyn_components(self._c_point, q[0], q[1], v[0], v[1], tau[0], tau[1], math.cos, math.sin))

    # -- regressor (Property 5; regressor and split_regressor from Parameterised) ---
    def coefficient_regressor(self, q, x, a, xi=None):
        r"""Regressor in the eight coefficients: :math:`Y_c c = H a + C(q,x)\xi + F\xi + g`.

        Shape ``(..., 2, 8)``; ``xi`` defaults to ``x`` (form 2.14a).
        """
        q, x, a = (np.asarray(z, dtype=float) for z in (q, x, a))
        xi = x if xi is None else np.asarray(xi, dtype=float)
        c1, c2, s2 = np.cos(q[..., 0]), np.cos(q[..., 1]), np.sin(q[..., 1])
        c12 = np.cos(q[..., 0] + q[..., 1])
        a1, a2, x1, x2, xi1, xi2 = a[..., 0], a[..., 1], x[..., 0], x[..., 1], xi[..., 0], xi[..., 1]
        shape = np.broadcast_shapes(c1.shape, a1.shape, x1.shape, xi1.shape)
        zero = np.zeros(shape)
        row1 = (
            a1 + zero,
            2.0 * c2 * a1 + c2 * a2 - s2 * (x2 * xi1 + (x1 + x2) * xi2),
            a2 + zero,
            zero,
            xi1 + zero,
            zero,
            c1 + zero,
            c12 + zero,
        )
        row2 = (zero, c2 * a1 + s2 * x1 * xi1, a1 + zero, a2 + zero, zero, xi2 + zero, zero, c12 + zero)
        return np.stack((np.stack(row1, -1), np.stack(row2, -1)), -2)
