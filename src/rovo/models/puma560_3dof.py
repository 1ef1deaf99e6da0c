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
here in closed form (below). Checked
symbolically against the printed entries (``tests/control/test_force.py``), all agree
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

**Closed forms.** :math:`H = H_0 + p_ac_2M_a + p_bc_{23}M_b + p_cc_3M_c`
with :math:`p_a = m_3a_1a_2 + m_2a_1r_{x2}`, :math:`p_b = m_3a_1r_{x3}`,
:math:`p_c = m_3a_2r_{x3}` and the symmetric patterns

.. math::

    M_a = \begin{bmatrix} 2 & 1 & 0\\ 1 & 0 & 0\\ 0 & 0 & 0\end{bmatrix},\quad
    M_b = \begin{bmatrix} 2 & 1 & 1\\ 1 & 0 & 0\\ 1 & 0 & 0\end{bmatrix},\quad
    M_c = \begin{bmatrix} 2 & 2 & 1\\ 2 & 2 & 1\\ 1 & 1 & 0\end{bmatrix}.

With :math:`A = p_as_2`, :math:`B = p_bs_{23}`, :math:`\Gamma = p_cs_3`,
:math:`u = \dot q_1 + \dot q_2`, :math:`\sigma = u + \dot q_3`, the
Christoffel form is

.. math::

    C = \begin{bmatrix}
        -A\dot q_2 - B(\dot q_2 + \dot q_3) - \Gamma\dot q_3 & -Au - B\sigma - \Gamma\dot q_3 & -(B + \Gamma)\sigma \\
        (A + B)\dot q_1 - \Gamma\dot q_3 & -\Gamma\dot q_3 & -\Gamma\sigma \\
        B\dot q_1 + \Gamma u & \Gamma u & 0 \end{bmatrix},

    C\dot q = \begin{bmatrix}
        -A\dot q_2(\dot q_1 + u) - B(\dot q_2 + \dot q_3)(\dot q_1 + \sigma) - \Gamma\dot q_3(u + \sigma) \\
        (A + B)\dot q_1^2 - \Gamma\dot q_3(u + \sigma) \\
        B\dot q_1^2 + \Gamma u^2 \end{bmatrix}.

The closed forms are written once, component by component, over an
injected ``cos``/``sin`` (:mod:`rovo.models.componentwise`): numpy on large
batches, :mod:`math` sample by sample on small ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rovo._util.checks import choice, finite_array
from rovo.models.base import ArmModel
from rovo.models.componentwise import evaluate


def _pattern_sum(h, a, b, c):
    """Upper triangle ``(11, 12, 13, 22, 23, 33)`` of :math:`h + aM_a + bM_b + cM_c` (module docstring)."""
    h11, h12, h13, h22, h23, h33 = h
    return h11 + 2.0 * (a + b + c), h12 + a + b + 2.0 * c, h13 + b + c, h22 + 2.0 * c, h23 + c, h33


def _symmetric_entries(h):
    """The nine entries, row by row, of the symmetric matrix with upper triangle ``h``."""
    h11, h12, h13, h22, h23, h33 = h
    return h11, h12, h13, h12, h22, h23, h13, h23, h33


def _joint_trig(q2, q3, f):
    """``f`` (cos or sin) of the angles :math:`H` depends on, :math:`q_2, q_2 + q_3, q_3`."""
    return f(q2), f(q2 + q3), f(q3)


def _inertia(k, q2, q3, e1, e2, e3, cos):
    r"""Upper triangle of :math:`H(q) + \mathrm{diag}\,e`."""
    c2, c23, c3 = _joint_trig(q2, q3, cos)
    h11, h12, h13, h22, h23, h33 = k.h0
    return _pattern_sum((h11 + e1, h12, h13, h22 + e2, h23, h33 + e3), k.pa * c2, k.pb * c23, k.pc * c3)


def _inertia_matrix(k, q1, q2, q3, cos, sin):
    """The entries of :math:`H(q)`, row by row."""
    return _symmetric_entries(_inertia(k, q2, q3, 0.0, 0.0, 0.0, cos))


def _inertia_derivative(k, q1, q2, q3, cos, sin):
    r"""The entries of :math:`\partial H/\partial q_i`, :math:`i = 1, 2, 3` in turn, row by row (:math:`H` does not depend on :math:`q_1`)."""
    s2, s23, s3 = _joint_trig(q2, q3, sin)
    zero = (0.0,) * 6
    return (*_symmetric_entries(zero), *_symmetric_entries(_pattern_sum(zero, -k.pa * s2, -k.pb * s23, 0.0)),
            *_symmetric_entries(_pattern_sum(zero, 0.0, -k.pb * s23, -k.pc * s3)))


def _gravity(k, q1, q2, q3, cos, sin):
    """:math:`g(q)` of the module docstring."""
    q12 = q1 + q2
    g3 = k.g123 * cos(q12 + q3)
    g2 = k.g12 * cos(q12) + g3
    return k.g1c * cos(q1) + k.g1s * sin(q1) + g2, g2, g3


def _coriolis_terms(k, q2, q3, v1, v2, v3, sin):
    r""":math:`A = p_as_2`, :math:`B = p_bs_{23}`, :math:`\Gamma = p_cs_3`, :math:`u`, :math:`\sigma` of the module docstring."""
    s2, s23, s3 = _joint_trig(q2, q3, sin)
    u = v1 + v2
    return k.pa * s2, k.pb * s23, k.pc * s3, u, u + v3


def _coriolis_matrix(k, q1, q2, q3, v1, v2, v3, cos, sin):
    """The entries of :math:`C(q, v)` (module docstring), row by row."""
    A, B, G, u, sigma = _coriolis_terms(k, q2, q3, v1, v2, v3, sin)
    Gv3, Gsigma, Gu = G * v3, G * sigma, G * u
    return (-(A * v2 + B * (v2 + v3) + Gv3), -(A * u + B * sigma + Gv3), -(B * sigma + Gsigma),
            (A + B) * v1 - Gv3, -Gv3, -Gsigma,
            B * v1 + Gu, Gu, 0.0)


def _bias(k, q1, q2, q3, v1, v2, v3, cos, sin):
    r""":math:`C(q, v)v + Fv + g(q)` (2.8), :math:`C(q, v)v` in the closed form of the module docstring."""
    A, B, G, u, sigma = _coriolis_terms(k, q2, q3, v1, v2, v3, sin)
    g1, g2, g3 = _gravity(k, q1, q2, q3, cos, sin)
    x = G * v3 * (u + sigma)
    v1v1 = v1 * v1
    return (g1 + k.f1 * v1 - (A * v2 * (v1 + u) + B * (v2 + v3) * (v1 + sigma) + x),
            g2 + k.f2 * v2 + (A + B) * v1v1 - x,
            g3 + k.f3 * v3 + B * v1v1 + G * u * u)


def _solve_symmetric3(h, r1, r2, r3):
    r""":math:`H^{-1}r` by the adjugate, :math:`H^{-1} = \mathrm{adj}(H)/\det H`, from the upper triangle ``h`` of :math:`H`."""
    h11, h12, h13, h22, h23, h33 = h
    a11, a12, a13 = h22 * h33 - h23 * h23, h13 * h23 - h12 * h33, h12 * h23 - h13 * h22
    a22, a23, a33 = h11 * h33 - h13 * h13, h12 * h13 - h11 * h23, h11 * h22 - h12 * h12
    det = h11 * a11 + h12 * a12 + h13 * a13
    return (a11 * r1 + a12 * r2 + a13 * r3) / det, (a12 * r1 + a22 * r2 + a23 * r3) / det, (a13 * r1 + a23 * r2 + a33 * r3) / det


def _accel_damped(k, q1, q2, q3, v1, v2, v3, t1, t2, t3, e1, e2, e3, cos, sin):
    r""":math:`(H(q) + \mathrm{diag}\,e)^{-1}[\tau - C(q, v)v - Fv - g(q)]`."""
    b1, b2, b3 = _bias(k, q1, q2, q3, v1, v2, v3, cos, sin)
    return _solve_symmetric3(_inertia(k, q2, q3, e1, e2, e3, cos), t1 - b1, t2 - b2, t3 - b3)


def _accel(k, q1, q2, q3, v1, v2, v3, t1, t2, t3, cos, sin):
    r"""Forward dynamics (3.1), :math:`H^{-1}(q)[\tau - C(q, v)v - Fv - g(q)]`."""
    return _accel_damped(k, q1, q2, q3, v1, v2, v3, t1, t2, t3, 0.0, 0.0, 0.0, cos, sin)


def _link_trig(q1, q2, q3, cos, sin):
    """Cosines and sines of the absolute link angles :math:`q_1, q_1 + q_2, q_1 + q_2 + q_3`, and the last angle."""
    t12 = q1 + q2
    t123 = t12 + q3
    return (cos(q1), cos(t12), cos(t123)), (sin(q1), sin(t12), sin(t123)), t123


def _tip_sums(a, w):
    r""":math:`(\sum_{l \ge j} a_lw_l)_{j = 1, 2, 3}`: the chain rule through the absolute link angles."""
    r3 = a[2] * w[2]
    r2 = a[1] * w[1] + r3
    return a[0] * w[0] + r2, r2, r3


def _pose(k, q1, q2, q3, cos, sin):
    """Tool pose :math:`(x, y, \\phi)` (module docstring)."""
    a = k.a
    c, s, t123 = _link_trig(q1, q2, q3, cos, sin)
    return a[0] * c[0] + a[1] * c[1] + a[2] * c[2], a[0] * s[0] + a[1] * s[1] + a[2] * s[2], t123


def _jacobian(k, q1, q2, q3, cos, sin):
    r""":math:`J`, row by row: :math:`J_{xj} = -\sum_{l \ge j} a_ls_l`, :math:`J_{yj} = \sum_{l \ge j} a_lc_l`, :math:`J_{\phi j} = 1`."""
    c, s, _ = _link_trig(q1, q2, q3, cos, sin)
    x1, x2, x3 = _tip_sums(k.a, s)
    return (-x1, -x2, -x3, *_tip_sums(k.a, c), 1.0, 1.0, 1.0)


def _jacobian_dot(k, q1, q2, q3, v1, v2, v3, cos, sin):
    r""":math:`\dot J`: :func:`_jacobian` with :math:`s_l \to c_l\omega_l`, :math:`c_l \to -s_l\omega_l` (:math:`\omega_l` the link angle rates)."""
    c, s, _ = _link_trig(q1, q2, q3, cos, sin)
    w12 = v1 + v2
    w = (v1, w12, w12 + v3)
    x1, x2, x3 = _tip_sums(k.a, (c[0] * w[0], c[1] * w[1], c[2] * w[2]))
    y1, y2, y3 = _tip_sums(k.a, (s[0] * w[0], s[1] * w[1], s[2] * w[2]))
    return (-x1, -x2, -x3, -y1, -y2, -y3, 0.0, 0.0, 0.0)


class _Constants:
    """The lumped constants of the closed forms (module docstring), as plain floats for the per-sample path."""

    def __init__(self, p: "Puma560ThreeDofParams"):
        self.pa = p.m3 * p.a1 * p.a2 + p.m2 * p.a1 * p.r_x2  # coefficient of c2 M_a
        self.pb = p.m3 * p.a1 * p.r_x3  # of c23 M_b
        self.pc = p.m3 * p.a2 * p.r_x3  # of c3 M_c
        h13 = p.I_z3 + p.m3 * p.r_x3**2
        self.h0 = (  # upper triangle of H_0
            p.I_m1 + p.I_z1 + p.I_z2 + p.I_z3 + p.m1 * (p.r_x1**2 + p.r_y1**2) + p.m2 * (p.a1**2 + p.r_x2**2)
            + p.m3 * (p.a1**2 + p.a2**2 + p.r_x3**2),
            p.I_z2 + p.I_z3 + p.m2 * p.r_x2**2 + p.m3 * (p.a2**2 + p.r_x3**2), h13,
            p.I_m2 + p.I_z2 + p.I_z3 + p.m2 * p.r_x2**2 + p.m3 * (p.a2**2 + p.r_x3**2), h13,
            p.I_m3 + h13,
        )
        self.f1, self.f2, self.f3 = p.f1, p.f2, p.f3
        self.a = (p.a1, p.a2, p.a3)  # link lengths (kinematics)
        mg1, mg2, mg3 = (m * p.gravity for m in (p.m1, p.m2, p.m3))
        self.g1c = mg1 * p.r_x1 + (mg2 + mg3) * p.a1  # of c1 in g1
        self.g1s = -mg1 * p.r_y1  # of s1 in g1
        self.g12 = mg2 * p.r_x2 + mg3 * p.a2  # of c12 in g1 and g2
        self.g123 = mg3 * p.r_x3  # of c123 in g1, g2 and g3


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
        self.params = params
        self._k = _Constants(params)
        self._F = np.diag([params.f1, params.f2, params.f3])

    # -- dynamics --------------------------------------------------------------------
    @property
    def F(self) -> np.ndarray:
        return self._F

    @property
    def tau_max(self) -> np.ndarray:
        return np.asarray(self.params.tau_max, dtype=float)

    def H(self, q):
        r""":math:`H(q) = H_0 + p_ac_2M_a + p_bc_{23}M_b + p_cc_3M_c` (module docstring), shape ``(..., 3, 3)``."""
        return evaluate(_inertia_matrix, self._k, (3, 3), q)

    def dH(self, q) -> np.ndarray:
        """:math:`\\partial H / \\partial q_i`, shape ``(..., n, n, n)`` with ``i`` first."""
        return evaluate(_inertia_derivative, self._k, (3, 3, 3), q)

    def C(self, q, v):
        r"""Christoffel form :math:`C_{kj} = \sum_i \tfrac12(\partial_i H_{kj} + \partial_j H_{ki} - \partial_k H_{ij})v_i`, in the closed form of the module docstring."""
        return evaluate(_coriolis_matrix, self._k, (3, 3), q, v)

    def bias(self, q, v):
        r""":math:`C(q, v)v + Fv + g(q)` (2.8), :math:`C(q, v)v` in the closed form of the module docstring."""
        return evaluate(_bias, self._k, (3,), q, v)

    def g(self, q):
        """Gravity torque :math:`g(q)` of the module docstring, shape ``(..., 3)``."""
        return evaluate(_gravity, self._k, (3,), q)

    def fdyn(self, q, v, tau):
        r"""Forward dynamics (3.1), :math:`H^{-1}(q)[\tau - C(q,v)v - Fv - g(q)]`, in closed form (:func:`~rovo.models.componentwise.evaluate`)."""
        return evaluate(_accel, self._k, (3,), q, v, tau)

    def fdyn_damped(self, q, v, tau, e):
        r""":math:`(H(q) + \mathrm{diag}(e))^{-1}[\tau - \text{bias}(q, v)]`, in closed form (:func:`~rovo.models.componentwise.evaluate`)."""
        return evaluate(_accel_damped, self._k, (3,), q, v, tau, e)

    def fdyn_point(self, q, v, tau) -> list[float]:
        """Forward dynamics of one sample on floats."""
        return list(_accel(self._k, *q, *v, *tau, math.cos, math.sin))

    def fdyn_damped_point(self, q, v, tau, e) -> list[float]:
        """:meth:`fdyn_damped` of one sample on floats."""
        return list(_accel_damped(self._k, *q, *v, *tau, *e, math.cos, math.sin))

    # -- kinematics ------------------------------------------------------------------
    def forward_kinematics(self, q) -> np.ndarray:
        """Tool pose ``(x, y, phi)`` in m, m, rad, shape ``(..., 3)``."""
        return evaluate(_pose, self._k, (3,), q)

    @property
    def has_kinematics(self) -> bool:
        """The planar subset has the end-effector kinematics of chapter 5."""
        return True

    def jacobian(self, q) -> np.ndarray:
        """:math:`J = \\partial x / \\partial q` of 5.4.1, shape ``(..., 3, 3)``."""
        return evaluate(_jacobian, self._k, (3, 3), q)

    def jacobian_dot(self, q, v) -> np.ndarray:
        """:math:`\\dot J(q, \\dot q)`, shape ``(..., 3, 3)``."""
        return evaluate(_jacobian_dot, self._k, (3, 3), q, v)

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
