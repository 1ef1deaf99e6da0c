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
:mod:`math` on one sample at the speed a control loop needs. The batched
forward dynamics take the :mod:`math` form sample by sample on a small batch
(:func:`~rovo.models.componentwise.evaluate`): on four samples about 2.4x
faster than on arrays.
"""

from __future__ import annotations

import math

import numpy as np

from rovo._util.checks import finite_array
from rovo.models.base import ArmModel, UnknownPointForm
from rovo.models.componentwise import evaluate
from rovo.models.parameterisation import LinearParameterisation, Parameterised

COEFFICIENTS = ("alpha", "beta", "delta", "epsilon", "f1", "f2", "gamma1", "gamma2")


def _fdyn_components(c, q1, q2, v1, v2, t1, t2, cos, sin):
    """Forward dynamics by the closed-form 2x2 inverse; works on floats or arrays."""
    return _fdyn_damped_components(c, q1, q2, v1, v2, t1, t2, 0.0, 0.0, cos, sin)


def _fdyn_damped_components(c, q1, q2, v1, v2, t1, t2, e1, e2, cos, sin):
    r""":math:`(H + \mathrm{diag}(e))^{-1}[\tau - C(q, v)v - Fv - g]` by the closed-form 2x2 inverse; floats or arrays."""
    alpha, beta, delta, epsilon, f1, f2, gamma1, gamma2 = c
    # H + diag(e) written out rather than through _inertia_entries: this is every observer's and the plant's
    # forward dynamics, and the call would cost a fifth of the one-sample path (0.65 -> 0.79 us)
    c2 = cos(q2)
    bs2 = beta * sin(q2)
    gc12 = gamma2 * cos(q1 + q2)
    h11 = alpha + 2.0 * beta * c2 + e1
    h12 = delta + beta * c2
    h22 = epsilon + e2
    r1 = t1 + bs2 * (v2 * v1 + (v1 + v2) * v2) - f1 * v1 - gamma1 * cos(q1) - gc12
    r2 = t2 - bs2 * v1 * v1 - f2 * v2 - gc12
    det = h11 * h22 - h12 * h12
    return (h22 * r1 - h12 * r2) / det, (h11 * r2 - h12 * r1) / det


def _inertia_entries(c, c2):
    r""":math:`H_{11} = \alpha + 2\beta c_2`, :math:`H_{12} = \delta + \beta c_2`, :math:`H_{22} = \varepsilon` from :math:`c_2 = \cos q_2`; floats or arrays."""
    alpha, beta, delta, epsilon = c[:4]
    bc2 = beta * c2
    return alpha + 2.0 * bc2, delta + bc2, epsilon


def _inertia_components(c, q1, q2, cos, sin):
    """:math:`H(q)`, row-major; works on floats or arrays."""
    h11, h12, h22 = _inertia_entries(c, cos(q2))
    return h11, h12, h12, h22


def _coriolis_components(c, q1, q2, v1, v2, cos, sin):
    r""":math:`C(q, v) = \beta s_2 \begin{bmatrix}-v_2 & -(v_1 + v_2)\\ v_1 & 0\end{bmatrix}`, row-major; floats or arrays."""
    bs2 = c[1] * sin(q2)
    return -bs2 * v2, -bs2 * (v1 + v2), bs2 * v1, 0.0


def _gravity_components(c, q1, q2, cos, sin):
    """:math:`g(q)`; works on floats or arrays."""
    gc12 = c[7] * cos(q1 + q2)
    return c[6] * cos(q1) + gc12, gc12


def _coefficient_rows(q1, q2, x1, x2, a1, a2, xi1, xi2, cos, sin):
    """The two rows of the coefficient regressor :math:`Y_c` (module docstring); floats or arrays."""
    c1, c2, s2, c12 = cos(q1), cos(q2), sin(q2), cos(q1 + q2)
    row1 = (a1, 2.0 * c2 * a1 + c2 * a2 - s2 * (x2 * xi1 + (x1 + x2) * xi2), a2, 0.0, xi1, 0.0, c1, c12)
    row2 = (0.0, c2 * a1 + s2 * x1 * xi1, a1, a2, 0.0, xi2, 0.0, c12)
    return row1, row2


class PlanarPointForm(UnknownPointForm):
    """One-sample dynamics of a :class:`PlanarTwoLink` in its unknown parameters, on plain floats.

    The coefficients are affine in the unknown parameters ``a``:
    :math:`c = c_k + M_u a` (:class:`~rovo.models.parameterisation.LinearParameterisation`),
    so an adaptive loop needs no model object per sample. :math:`M_u` is
    sparse (two to seven entries in the thesis models): the coefficients and
    the regressor :math:`Y_c M_u` loop over its non-zero entries.
    """

    def __init__(self, model: "PlanarTwoLink"):
        p = model.parameterisation
        known = p.matrix[:, p.known_index] @ model.theta[p.known_index]
        self._c_known = known.tolist()
        m_u = p.matrix[:, p.unknown_index]
        self.n_unknown = m_u.shape[1]
        self._entries = [(int(i), int(j), float(m_u[i, j])) for i, j in zip(*np.nonzero(m_u))]

    def coefficients(self, a) -> list[float]:
        """The eight lumped coefficients with the unknown parameters set to ``a``."""
        c = list(self._c_known)
        for i, j, m in self._entries:
            c[i] += m * a[j]
        return c

    def psi_and_regressor(self, c, q, x, tau) -> tuple[tuple[float, float], tuple[list[float], list[float]]]:
        r""":math:`\hat\psi` (3.1) with coefficients ``c``, and :math:`Y_u = Y_c(q, x, \hat\psi) M_u` (2.14a) as two rows."""
        q1, q2, x1, x2 = q[0], q[1], x[0], x[1]
        psi = _fdyn_components(c, q1, q2, x1, x2, tau[0], tau[1], math.cos, math.sin)
        row1, row2 = _coefficient_rows(q1, q2, x1, x2, psi[0], psi[1], x1, x2, math.cos, math.sin)
        y1, y2 = [0.0] * self.n_unknown, [0.0] * self.n_unknown
        for i, j, m in self._entries:
            y1[j] += row1[i] * m
            y2[j] += row2[i] * m
        return psi, (y1, y2)

    def regressor_product(self, Y, w) -> list[float]:
        """:math:`Y^T w` of two rows."""
        w1, w2 = w
        return [r1 * w1 + r2 * w2 for r1, r2 in zip(*Y)]

    def friction_slope(self, c, x) -> list[float]:
        """The viscous coefficients :math:`f_1, f_2` of ``c``: the friction is linear."""
        return [c[4], c[5]]

    def damped_psi(self, c, q, x, tau, e) -> list[float]:
        r""":math:`(\hat H + \mathrm{diag}(e))^{-1}[\tau - \hat b]` in closed form with coefficients ``c``."""
        return list(_fdyn_damped_components(c, q[0], q[1], x[0], x[1], tau[0], tau[1], e[0], e[1], math.cos, math.sin))

    def inertia_positive(self, c, q) -> bool:
        r"""True if :math:`H(q) \succ 0` with coefficients ``c``: :math:`H_{11} > 0` and :math:`\det H > 0`."""
        h11, h12, h22 = _inertia_entries(c, math.cos(q[1]))
        return h11 > 0.0 and h11 * h22 - h12 * h12 > 0.0


def _inertia_product_components(c, q2, a1, a2, cos):
    """:math:`H(q)a` component by component; works on floats or arrays."""
    h11, h12, h22 = _inertia_entries(c, cos(q2))
    return h11 * a1 + h12 * a2, h12 * a1 + h22 * a2


def _damped_derivative_components(c, q1, q2, v1, v2, t1, t2, e1, e2, cos, sin):
    r"""The damped acceleration and its Jacobians (:meth:`PlanarTwoLink.fdyn_derivatives`), entry by entry.

    Returns ``(a1, a2)``, then the row-major entries of ``dq``, ``dv`` and
    ``dtau`` (4 each); works on floats or arrays.
    """
    beta, f1, f2, gamma1, gamma2 = c[1], c[4], c[5], c[6], c[7]
    c2, s2 = cos(q2), sin(q2)
    gc12, gs12 = gamma2 * cos(q1 + q2), gamma2 * sin(q1 + q2)
    h11, h12, h22 = _inertia_entries(c, c2)
    h11, h22 = h11 + e1, h22 + e2
    det = h11 * h22 - h12 * h12
    i11, i12, i22 = h22 / det, -h12 / det, h11 / det  # (H + E)^{-1}
    bs2, bc2 = beta * s2, beta * c2
    cv1, cv2 = -(2.0 * v1 * v2 + v2 * v2), v1 * v1  # C(q, v)v / (beta s2)
    r1 = t1 - bs2 * cv1 - f1 * v1 - gamma1 * cos(q1) - gc12
    r2 = t2 - bs2 * cv2 - f2 * v2 - gc12
    a1, a2 = i11 * r1 + i12 * r2, i12 * r1 + i22 * r2
    # d(bias)/dq + (dH/dq) a: column q1 (gravity only) and column q2
    b11, b21 = -gamma1 * sin(q1) - gs12, -gs12
    b12 = bc2 * cv1 - gs12 - bs2 * (2.0 * a1 + a2)
    b22 = bc2 * cv2 - gs12 - bs2 * a1
    # 2C(q, v) + F
    w11, w12 = f1 - 2.0 * bs2 * v2, -2.0 * bs2 * (v1 + v2)
    w21, w22 = 2.0 * bs2 * v1, f2
    return (a1, a2,
            -(i11 * b11 + i12 * b21), -(i11 * b12 + i12 * b22), -(i12 * b11 + i22 * b21), -(i12 * b12 + i22 * b22),
            -(i11 * w11 + i12 * w21), -(i11 * w12 + i12 * w22), -(i12 * w11 + i22 * w21), -(i12 * w12 + i22 * w22),
            i11, i12, i12, i22)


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
        return self._evaluate(_inertia_components, (2, 2), q)

    def C(self, q, v):
        return self._evaluate(_coriolis_components, (2, 2), q, v)

    def g(self, q):
        return self._evaluate(_gravity_components, (2,), q)

    def bias(self, q, v):
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        friction = np.stack((self._c[4] * v[..., 0], self._c[5] * v[..., 1]), -1)
        c_v = np.einsum("...ij,...j->...i", self.C(q, v), v)
        return c_v + friction + self.g(q)

    def fdyn(self, q, v, tau):
        """Forward dynamics (3.1) by the closed-form 2x2 inverse; a small batch sample by sample on floats (module docstring)."""
        return self._evaluate(_fdyn_components, (2,), q, v, tau)

    def _evaluate(self, fn, trailing: tuple, *arrays) -> np.ndarray:
        """The closed form ``fn`` on this arm's coefficients (:func:`~rovo.models.componentwise.evaluate`)."""
        if self._c_point is None:  # batched parameters
            return evaluate(fn, self._c, trailing, *arrays, batched_constants=True)
        return evaluate(fn, self._c_point, trailing, *arrays)

    def fdyn_damped(self, q, v, tau, e):
        """:meth:`~rovo.models.base.ArmModel.fdyn_damped` by the closed-form 2x2 inverse."""
        return self._evaluate(_fdyn_damped_components, (2,), q, v, tau, e)

    def fdyn_damped_point(self, q, v, tau, e):
        if self._c_point is None:
            return super().fdyn_damped_point(q, v, tau, e)
        return list(_fdyn_damped_components(self._c_point, q[0], q[1], v[0], v[1], tau[0], tau[1], e[0], e[1], math.cos,
                                            math.sin))

    def fdyn_point(self, q, v, tau):
        if self._c_point is None:
            return super().fdyn_point(q, v, tau)
        return list(_fdyn_components(self._c_point, q[0], q[1], v[0], v[1], tau[0], tau[1], math.cos, math.sin))

    @property
    def unknown_point_form(self) -> PlanarPointForm | None:
        """:class:`PlanarPointForm` of this arm (``None`` for batched parameters or no unknown ones)."""
        if self.theta.ndim != 1 or not self.unknown:
            return None
        return PlanarPointForm(self)

    def inertia_product(self, q, a):
        q, a = np.asarray(q, dtype=float), np.asarray(a, dtype=float)
        return np.stack(_inertia_product_components(self._c, q[..., 1], a[..., 0], a[..., 1], np.cos), -1)

    def inertia_product_point(self, q, a):
        if self._c_point is None:
            return super().inertia_product_point(q, a)
        return list(_inertia_product_components(self._c_point, q[1], a[0], a[1], math.cos))

    # -- derivatives (the extended Kalman filter) -----------------------------------
    def fdyn_derivatives(self, q, v, tau):
        r"""Jacobians of the forward dynamics in closed form, ``(dq, dv, dtau)`` each ``(..., 2, 2)``.

        With :math:`a = H^{-1}(\tau - b)`, :math:`b = C(q, v)v + Fv + g(q)`:

        .. math::

            \frac{\partial a}{\partial v} = -H^{-1}(2C(q, v) + F), \qquad
            \frac{\partial a}{\partial\tau} = H^{-1}, \qquad
            \frac{\partial a}{\partial q_j} = -H^{-1}\Big[\frac{\partial(Cv)}{\partial q_j}
                + \frac{\partial g}{\partial q_j} + \frac{\partial H}{\partial q_j}a\Big],

        where :math:`\partial(C(q,v)v)/\partial v = 2C(q, v)` by Property 3
        (:math:`C(q,x)\xi = C(q,\xi)x`), only :math:`q_2` enters :math:`H` and
        :math:`Cv`: :math:`\partial H/\partial q_2 = -\beta s_2\begin{bmatrix}2 & 1\\ 1 & 0\end{bmatrix}`,
        :math:`\partial(Cv)/\partial q_2 = \beta c_2[-(2v_1v_2 + v_2^2),\ v_1^2]^T`, and
        :math:`\partial g/\partial q = -\begin{bmatrix}\gamma_1s_1 + \gamma_2s_{12} & \gamma_2s_{12}\\
        \gamma_2s_{12} & \gamma_2s_{12}\end{bmatrix}`.
        """
        return self.fdyn_damped_derivatives(q, v, tau, np.zeros(2))

    def fdyn_damped_derivatives(self, q, v, tau, e):
        r"""Jacobians of :meth:`fdyn_damped`: those of :meth:`fdyn_derivatives` with :math:`H + \mathrm{diag}(e)` for :math:`H` (``e`` held)."""
        q, v, tau, e = (np.asarray(x, dtype=float) for x in (q, v, tau, e))
        shape = np.broadcast_shapes(q.shape, v.shape, tau.shape, e.shape, np.shape(self._c[0]) + (2,))[:-1]
        parts = _damped_derivative_components(
            self._c, q[..., 0], q[..., 1], v[..., 0], v[..., 1], tau[..., 0], tau[..., 1], e[..., 0], e[..., 1], np.cos, np.sin
        )
        parts = [np.broadcast_to(x, shape) for x in parts[2:]]
        return tuple(np.stack((np.stack(parts[k:k + 2], -1), np.stack(parts[k + 2:k + 4], -1)), -2) for k in (0, 4, 8))

    def fdyn_damped_derivatives_point(self, q, v, tau, e):
        """One sample in closed form on floats: ``(a, dq, dv, dtau)`` as arrays."""
        if self._c_point is None:
            return super().fdyn_damped_derivatives_point(q, v, tau, e)
        p = _damped_derivative_components(self._c_point, float(q[0]), float(q[1]), float(v[0]), float(v[1]), float(tau[0]),
                                          float(tau[1]), float(e[0]), float(e[1]), math.cos, math.sin)
        return (np.array(p[:2]),) + tuple(np.array(((p[k], p[k + 1]), (p[k + 2], p[k + 3]))) for k in (2, 6, 10))

    # -- regressor (Property 5; regressor and split_regressor from Parameterised) ---
    def coefficient_regressor(self, q, x, a, xi=None):
        r"""Regressor in the eight coefficients: :math:`Y_c c = H a + C(q,x)\xi + F\xi + g`.

        Shape ``(..., 2, 8)``; ``xi`` defaults to ``x`` (form 2.14a).
        """
        q, x, a = (np.asarray(z, dtype=float) for z in (q, x, a))
        xi = x if xi is None else np.asarray(xi, dtype=float)
        rows = _coefficient_rows(q[..., 0], q[..., 1], x[..., 0], x[..., 1], a[..., 0], a[..., 1], xi[..., 0],
                                 xi[..., 1], np.cos, np.sin)
        shape = np.broadcast_shapes(q[..., 0].shape, a[..., 0].shape, x[..., 0].shape, xi[..., 0].shape)
        return np.stack([np.stack([np.broadcast_to(e, shape) for e in row], -1) for row in rows], -2)
