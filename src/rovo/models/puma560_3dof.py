r"""PUMA-560 subset as a planar three-joint arm for contact force control, thesis 5.4.1.

Link 1 is the PUMA's second link, link 2 its third and fourth, link 3 its
fifth and sixth with the force sensor and tool. With :math:`c_2 = \cos q_2`,
:math:`c_{23} = \cos(q_2 + q_3)` etc., the inertia matrix is

.. math::

    H_{11} &= I_{m1} + I_{z1} + I_{z2} + I_{z3} + m_1(r_{x1}^2 + r_{y1}^2) + m_2(a_1^2 + r_{x2}^2 + 2a_1r_{x2}c_2) \\
           &\quad + m_3(a_1^2 + a_2^2 + r_{x3}^2 + 2a_1a_2c_2 + 2a_1r_{x3}c_{23} + 2a_2r_{x3}c_3) \\
    H_{12} &= I_{z2} + I_{z3} + m_2(r_{x2}^2 + a_1r_{x2}c_2) + m_3(a_2^2 + r_{x3}^2 + a_1a_2c_2 + a_1r_{x3}c_{23} + 2a_2r_{x3}c_3) \\
    H_{13} &= I_{z3} + m_3(r_{x3}^2 + a_1r_{x3}c_{23} + a_2r_{x3}c_3) \\
    H_{22} &= I_{m2} + I_{z2} + I_{z3} + m_2r_{x2}^2 + m_3(a_2^2 + r_{x3}^2 + 2a_2r_{x3}c_3) \\
    H_{23} &= I_{z3} + m_3(r_{x3}^2 + a_2r_{x3}c_3), \qquad
    H_{33} = I_{m3} + I_{z3} + m_3r_{x3}^2

(the OCR prints :math:`I_{m1}` in :math:`H_{22}` and :math:`H_{33}`; the motor
inertias of joints 2 and 3 belong there). The Coriolis matrix is the
Christoffel form derived from :math:`H`,
:math:`C_{kj} = \sum_i \tfrac12(\partial_i H_{kj} + \partial_j H_{ki} - \partial_k H_{ij})\dot q_i`,
computed from the analytic :math:`\partial H/\partial q`. Checked
symbolically against the printed entries (``tests/test_force.py``), all agree
except :math:`C_{11}`, which is printed with two misprints:
:math:`-m_2a_1r_{x2}\dot q_1s_2` for :math:`-m_2a_1r_{x2}\dot q_2s_2`, and
:math:`-m_3a_1r_{x3}(\dot q_1 + \dot q_2)s_{23}` for
:math:`-m_3a_1r_{x3}(\dot q_2 + \dot q_3)s_{23}`; the derived entry is
:math:`-(m_3a_1a_2 + m_2a_1r_{x2})\dot q_2s_2 - m_3a_1r_{x3}(\dot q_2 + \dot q_3)s_{23} - m_3a_2r_{x3}\dot q_3s_3`.

Gravity acts along :math:`-y` with :math:`q_1` measured from the horizontal
:math:`x` axis:
:math:`g_1 = m_1g(r_{x1}c_1 - r_{y1}s_1) + m_2g(a_1c_1 + r_{x2}c_{12}) + m_3g(a_1c_1 + a_2c_{12} + r_{x3}c_{123})`,
:math:`g_2 = m_2gr_{x2}c_{12} + m_3g(a_2c_{12} + r_{x3}c_{123})`,
:math:`g_3 = m_3gr_{x3}c_{123}`; :math:`F = \mathrm{diag}(f_1, f_2, f_3)`.

Kinematics: the tool pose :math:`x = [a_1c_1 + a_2c_{12} + a_3c_{123},\
a_1s_1 + a_2s_{12} + a_3s_{123},\ q_1 + q_2 + q_3]` (m, m, rad), its
Jacobian :math:`J` as printed, and :math:`\dot J(q, \dot q)` in closed form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import choice, finite_array
from .base import ArmModel


@dataclass(frozen=True)
class Puma560ThreeDofParams:
    """Parameters of 5.4.1 (units in the comments)."""

    a1: float = 0.432  # m, link lengths
    a2: float = 0.433  # m
    a3: float = 0.15  # m
    I_z1: float = 0.539  # kg m^2, link inertias about their mass centres
    I_z2: float = 0.212  # kg m^2
    I_z3: float = 0.006  # kg m^2
    I_m1: float = 4.71  # kg m^2, motor inertias reflected to the joints
    I_m2: float = 0.830  # kg m^2
    I_m3: float = 0.179  # kg m^2
    m1: float = 17.4  # kg
    m2: float = 5.62  # kg
    m3: float = 1.00  # kg
    r_x1: float = 0.068  # m, mass-centre offsets in the link frames
    r_y1: float = 0.006  # m
    r_x2: float = 0.070  # m
    r_x3: float = -0.010  # m
    f1: float = 27.4  # N m s/rad, viscous friction
    f2: float = 4.54  # N m s/rad
    f3: float = 5.0  # N m s/rad
    gravity: float = 9.81  # m/s^2, along -y
    tau_max: tuple[float, float, float] = (156.0, 63.3, 15.0)  # N m; the thesis gives none for joint 3 here


class Puma560ThreeDof(ArmModel):
    """The planar 3-DOF PUMA subset of 5.4.1 with its kinematics (module docstring)."""

    name = "puma560-3dof-planar"
    n_dof = 3

    def __init__(self, params: Puma560ThreeDofParams = Puma560ThreeDofParams()):
        p = self.params = params
        self._pa = p.m3 * p.a1 * p.a2 + p.m2 * p.a1 * p.r_x2  # coefficient of c2
        self._pb = p.m3 * p.a1 * p.r_x3  # of c23
        self._pc = p.m3 * p.a2 * p.r_x3  # of c3
        h13 = p.I_z3 + p.m3 * p.r_x3**2
        self._h0 = np.array([
            [p.I_m1 + p.I_z1 + p.I_z2 + p.I_z3 + p.m1 * (p.r_x1**2 + p.r_y1**2) + p.m2 * (p.a1**2 + p.r_x2**2)
             + p.m3 * (p.a1**2 + p.a2**2 + p.r_x3**2),
             p.I_z2 + p.I_z3 + p.m2 * p.r_x2**2 + p.m3 * (p.a2**2 + p.r_x3**2), h13],
            [0.0, p.I_m2 + p.I_z2 + p.I_z3 + p.m2 * p.r_x2**2 + p.m3 * (p.a2**2 + p.r_x3**2), h13],
            [0.0, 0.0, p.I_m3 + h13],
        ])
        self._h0 = np.triu(self._h0) + np.triu(self._h0, 1).T
        # H = H0 + pa*c2*Ma + pb*c23*Mb + pc*c3*Mc with symmetric patterns:
        self._Ma = np.array([[2.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
        self._Mb = np.array([[2.0, 1.0, 1.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
        self._Mc = np.array([[2.0, 2.0, 1.0], [2.0, 2.0, 1.0], [1.0, 1.0, 0.0]])
        self._F = np.diag([p.f1, p.f2, p.f3])

    # -- dynamics --------------------------------------------------------------------
    @property
    def F(self) -> np.ndarray:
        return self._F

    @property
    def tau_max(self) -> np.ndarray:
        return np.asarray(self.params.tau_max, dtype=float)

    def _trig(self, q):
        q = np.asarray(q, dtype=float)
        return np.cos(q[..., 1]), np.cos(q[..., 1] + q[..., 2]), np.cos(q[..., 2]), q

    def H(self, q):
        c2, c23, c3, _ = self._trig(q)
        e = lambda x: x[..., None, None]  # noqa: E731 - broadcast a scalar field over the matrix
        return self._h0 + e(self._pa * c2) * self._Ma + e(self._pb * c23) * self._Mb + e(self._pc * c3) * self._Mc

    def dH(self, q) -> np.ndarray:
        """:math:`\\partial H / \\partial q_i`, shape ``(..., n, n, n)`` with ``i`` first."""
        q = np.asarray(q, dtype=float)
        s2, s23, s3 = np.sin(q[..., 1]), np.sin(q[..., 1] + q[..., 2]), np.sin(q[..., 2])
        e = lambda x: x[..., None, None]  # noqa: E731
        d1 = np.zeros(q.shape[:-1] + (3, 3))
        d2 = -e(self._pa * s2) * self._Ma - e(self._pb * s23) * self._Mb
        d3 = -e(self._pb * s23) * self._Mb - e(self._pc * s3) * self._Mc
        return np.stack((d1, d2, d3), axis=-3)

    def C(self, q, v):
        r"""Christoffel form :math:`C_{kj} = \sum_i \tfrac12(\partial_i H_{kj} + \partial_j H_{ki} - \partial_k H_{ij})v_i`."""
        dH, v = self.dH(q), np.asarray(v, dtype=float)
        term1 = np.einsum("...ikj,...i->...kj", dH, v)
        term2 = np.einsum("...jki,...i->...kj", dH, v)
        term3 = np.einsum("...kij,...i->...kj", dH, v)
        return 0.5 * (term1 + term2 - term3)

    def bias(self, q, v):
        r""":math:`C(q, v)v + Fv + g(q)` with :math:`(Cv)_k = \sum_{ij}(\partial_iH_{kj} - \tfrac12\partial_kH_{ij})v_iv_j`."""
        dH, v = self.dH(q), np.asarray(v, dtype=float)
        c_v = np.einsum("...ikj,...i,...j->...k", dH, v, v) - 0.5 * np.einsum("...kij,...i,...j->...k", dH, v, v)
        return c_v + v @ self._F.T + self.g(q)

    def g(self, q):
        p = self.params
        q = np.asarray(q, dtype=float)
        c1, s1 = np.cos(q[..., 0]), np.sin(q[..., 0])
        c12, c123 = np.cos(q[..., 0] + q[..., 1]), np.cos(q.sum(axis=-1))
        g3 = p.m3 * p.gravity * p.r_x3 * c123
        g2 = p.m2 * p.gravity * p.r_x2 * c12 + p.m3 * p.gravity * (p.a2 * c12 + p.r_x3 * c123)
        g1 = (p.m1 * p.gravity * (p.r_x1 * c1 - p.r_y1 * s1) + p.m2 * p.gravity * (p.a1 * c1 + p.r_x2 * c12)
              + p.m3 * p.gravity * (p.a1 * c1 + p.a2 * c12 + p.r_x3 * c123))
        return np.stack((g1, g2, g3), -1)

    # -- kinematics ------------------------------------------------------------------
    def _angles(self, q):
        q = np.asarray(q, dtype=float)
        return q[..., 0], q[..., 0] + q[..., 1], q.sum(axis=-1)

    def forward_kinematics(self, q) -> np.ndarray:
        """Tool pose ``(x, y, phi)`` in m, m, rad, shape ``(..., 3)``."""
        p = self.params
        t1, t12, t123 = self._angles(q)
        x = p.a1 * np.cos(t1) + p.a2 * np.cos(t12) + p.a3 * np.cos(t123)
        y = p.a1 * np.sin(t1) + p.a2 * np.sin(t12) + p.a3 * np.sin(t123)
        return np.stack((x, y, t123), -1)

    @property
    def has_kinematics(self) -> bool:
        """The planar subset has the end-effector kinematics of chapter 5."""
        return True

    def jacobian(self, q) -> np.ndarray:
        """:math:`J = \\partial x / \\partial q` of 5.4.1, shape ``(..., 3, 3)``."""
        p = self.params
        t1, t12, t123 = self._angles(q)
        s = (p.a1 * np.sin(t1), p.a2 * np.sin(t12), p.a3 * np.sin(t123))
        c = (p.a1 * np.cos(t1), p.a2 * np.cos(t12), p.a3 * np.cos(t123))
        row_x = np.stack((-(s[0] + s[1] + s[2]), -(s[1] + s[2]), -s[2]), -1)
        row_y = np.stack((c[0] + c[1] + c[2], c[1] + c[2], c[2]), -1)
        return np.stack((row_x, row_y, np.ones_like(row_x)), -2)

    def jacobian_dot(self, q, v) -> np.ndarray:
        """:math:`\\dot J(q, \\dot q)`, shape ``(..., 3, 3)``."""
        p = self.params
        t1, t12, t123 = self._angles(q)
        v = np.asarray(v, dtype=float)
        w1, w12, w123 = v[..., 0], v[..., 0] + v[..., 1], v.sum(axis=-1)
        sd = (p.a1 * np.cos(t1) * w1, p.a2 * np.cos(t12) * w12, p.a3 * np.cos(t123) * w123)  # d/dt of a*sin
        cd = (-p.a1 * np.sin(t1) * w1, -p.a2 * np.sin(t12) * w12, -p.a3 * np.sin(t123) * w123)  # d/dt of a*cos
        row_x = np.stack((-(sd[0] + sd[1] + sd[2]), -(sd[1] + sd[2]), -sd[2]), -1)
        row_y = np.stack((cd[0] + cd[1] + cd[2], cd[1] + cd[2], cd[2]), -1)
        return np.stack((row_x, row_y, np.zeros_like(row_x)), -2)

    def inverse_kinematics(self, pose, *, elbow: str = "up") -> np.ndarray:
        """Joint angles for a tool pose ``(x, y, phi)``; ``elbow`` ``"up"`` (q2 > 0) or ``"down"``.

        Raises ``ValueError`` naming ``pose`` if the wrist point is out of reach.
        """
        choice(elbow, "elbow", {"up", "down"})
        p = self.params
        pose = finite_array(pose, "pose", last_dim=3)
        wx = pose[..., 0] - p.a3 * np.cos(pose[..., 2])
        wy = pose[..., 1] - p.a3 * np.sin(pose[..., 2])
        c2 = (wx**2 + wy**2 - p.a1**2 - p.a2**2) / (2 * p.a1 * p.a2)
        if np.any(np.abs(c2) > 1):
            raise ValueError(f"pose {pose.tolist()} is out of the arm's reach")
        q2 = np.arccos(c2) * (1.0 if elbow == "up" else -1.0)
        q1 = np.arctan2(wy, wx) - np.arctan2(p.a2 * np.sin(q2), p.a1 + p.a2 * np.cos(q2))
        return np.stack((q1, q2, pose[..., 2] - q1 - q2), -1)
