r"""The one-sample form of a URDF arm in its payload parameters, for the adaptive observer's loop."""

from __future__ import annotations

import numpy as np

from rovo.models.base import UnknownPointForm
from rovo.models.urdf.inertia import _inertia


class UrdfPointForm(UnknownPointForm):
    r"""One-sample dynamics of a :class:`~rovo.models.urdf.model.UrdfModel` in its payload parameters, through Pinocchio.

    The unknown parameters are the payload's ten :math:`\pi_p`, and they
    enter only the inertial parameters of the body that carries it,
    :math:`\pi_j = \pi_{j,k} + T\pi_p` (:math:`T` the change to the joint's
    frame: the payload block of the parameterisation's matrix). So the
    coefficients of an estimate are that body's Pinocchio inertia, and every
    call runs on one copy of the arm's Pinocchio model, its body :math:`j`
    set to the inertia the call is given: ``pin.aba`` for :math:`\hat\psi`,
    the ten columns of body :math:`j` of ``pin.computeJointTorqueRegressor``
    times :math:`T` for :math:`Y_u`, and ``pin.crba`` with Pinocchio's
    :math:`UDU^T` factorisation for the test :math:`\hat H(q) \succ 0`
    (every pivot of :math:`D` > 0). The semi-implicit update's solve runs
    ``pin.aba`` on a second copy whose armature also holds :math:`e`.
    """

    def __init__(self, model):
        p = model.parameterisation
        joint = model._payload_joint
        rows = slice(10 * (joint - 1), 10 * joint)  # the only rows of the matrix the payload enters
        known = p.matrix[:, p.known_index] @ model.theta[p.known_index]
        self.n_unknown = len(p.unknown)
        self._pi_known = known[rows]
        T = p.matrix[rows, p.unknown_index]
        # the identity where the payload link is the joint's own body (the default, the last joint's child link)
        self._T = None if np.array_equal(T, np.eye(10)) else T
        self._rows = rows
        self._arm, self._pin, self._joint = model, model._pin, joint
        self._m = model.pinocchio_model.copy()
        self._d = self._m.createData()
        self._inertias, self._D = self._m.inertias, self._d.D  # views into the model and its data, read per sample
        self._q = np.zeros(model.n_dof)  # scratch of inertia_positive
        self._inertia = None  # the inertia body j has in self._m
        self._damped = None  # [model, data, inertia of body j, e] of damped_psi, made on its first call

    def _use(self, c) -> None:
        if c is not self._inertia:
            self._inertias[self._joint] = c
            self._inertia = c

    def coefficients(self, a):
        r"""The Pinocchio inertia of the payload's body, :math:`\pi_{j,k} + T a`."""
        return _inertia(self._pin, self._pi_known + (a if self._T is None else self._T @ np.asarray(a, dtype=float)))

    def psi_and_regressor(self, c, q, x, tau) -> tuple[list[float], np.ndarray]:
        r""":math:`\hat\psi` by ``pin.aba``, and :math:`Y_u(q, x, \hat\psi)` of shape ``(n, 10)``.

        :math:`Y_u` is the payload body's ten columns of
        ``pin.computeJointTorqueRegressor`` (on the arrays ``pin.aba`` ran
        on), times :math:`T`.
        """
        self._use(c)
        arm = self._arm
        psi = arm._aba_point(self._m, self._d, q, x, tau)
        Y = self._pin.computeJointTorqueRegressor(self._m, self._d, arm._qa, arm._va, psi)[:, self._rows]
        return psi.tolist(), (Y if self._T is None else Y @ self._T)

    def regressor_product(self, Y, w) -> list[float]:
        """:math:`Y^T w`."""
        return np.dot(w, Y).tolist()

    def friction_slope(self, c, x) -> list[float]:
        """The arm's own friction slope: the payload carries no friction."""
        return self._arm.friction_slope_point(x)

    def damped_psi(self, c, q, x, tau, e) -> list[float]:
        r""":math:`(\hat H(q) + \mathrm{diag}(e))^{-1}[\tau - \hat b(q, x)]`: ``pin.aba`` on the copy with body :math:`j` at ``c`` and ``e`` added to the armature."""
        if self._damped is None:
            m = self._m.copy()
            self._damped = [m, m.createData(), None, None]
        damped = self._damped
        m = damped[0]
        if c is not damped[2]:
            m.inertias[self._joint] = c
            damped[2] = c
        if e != damped[3]:
            m.armature = self._arm._armature + np.asarray(e, dtype=float)
            damped[3] = list(e)
        return self._arm._aba_point(m, damped[1], q, x, tau).tolist()

    def inertia_positive(self, c, q) -> bool:
        r"""True if :math:`\hat H(q) \succ 0`: every pivot of the :math:`UDU^T` factorisation of ``pin.crba`` is > 0 (NaN is not)."""
        self._use(c)
        qa = self._q
        qa[:] = q
        self._pin.crba(self._m, self._d, qa)
        self._pin.cholesky.decompose(self._m, self._d)
        return all(map((0.0).__lt__, self._D.tolist()))
