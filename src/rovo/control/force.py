r"""Contact force control in Cartesian space, thesis 5.3 and 5.4.4.

Observer-based force controller (5.6):

.. math::

    \tau = J^TF_c, \quad
    F_c = F_{ext} + H_x\ddot x_v + C_x(q, \hat y)\dot x_v + F_x\dot x_v + g_x
          - B(J\hat y - \dot x_v) - G e, \quad e = x - x_v .

Hogan's impedance controller with a filtered velocity (5.4.4):

.. math::

    F_c = F_{ext} + C_x(q_n, \dot q_f)\dot x_f + F_x\dot x_f + g_x(q_n)
          + H_x\{\ddot x_v - M^{-1}[B(\dot x_f - \dot x_v) + G(x_n - x_v)]\},
    \quad \dot x_f = J(q_n)\dot q_f .

:math:`x_v` is the virtual trajectory (a reference pose), :math:`F_{ext}` the
measured contact force; positions in the model terms are the measured
:math:`q_n`. The Cartesian quantities are :func:`rovo.models.cartesian.cartesian_dynamics`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo._util.checks import positive_gain
from rovo.models.base import ArmModel, matvec
from rovo.models.cartesian import cartesian_dynamics
from rovo.observers.reference import Reference
from rovo.control.base import Controller


def _joint_torque(J, F_c):
    return np.einsum("...ji,...j->...i", J, F_c)


@dataclass(frozen=True)
class ContactForceControl(Controller):
    """The law (5.6). ``G`` (N/m, N m/rad) and ``B`` (N s/m, N m s/rad) per Cartesian coordinate."""

    model: ArmModel
    G: np.ndarray
    B: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "G", positive_gain(self.G, "G", self.model.n_dof))
        object.__setattr__(self, "B", positive_gain(self.B, "B", self.model.n_dof))

    def __call__(self, q_n, v_hat, ref: Reference, f_ext) -> np.ndarray:
        cd = cartesian_dynamics(self.model, q_n, v_hat)
        e = self.model.forward_kinematics(q_n) - ref.q
        F_c = (f_ext + matvec(cd.H_x, ref.a) + matvec(cd.C_x, ref.v) + matvec(cd.F_x, ref.v) + cd.g_x
               - self.B * (matvec(cd.J, v_hat) - ref.v) - self.G * e)
        return _joint_torque(cd.J, F_c)


@dataclass(frozen=True)
class HoganImpedance(Controller):
    """Hogan's impedance law (5.4.4): target inertia ``M`` (kg, kg m²), damping ``B``, stiffness ``G``."""

    model: ArmModel
    M: np.ndarray
    B: np.ndarray
    G: np.ndarray

    def __post_init__(self):
        n = self.model.n_dof
        object.__setattr__(self, "M", positive_gain(self.M, "M", n))
        object.__setattr__(self, "B", positive_gain(self.B, "B", n))
        object.__setattr__(self, "G", positive_gain(self.G, "G", n))

    def __call__(self, q_n, v_f, ref: Reference, f_ext) -> np.ndarray:
        cd = cartesian_dynamics(self.model, q_n, v_f)
        x_n, xdot_f = self.model.forward_kinematics(q_n), matvec(cd.J, v_f)
        target = ref.a - (self.B * (xdot_f - ref.v) + self.G * (x_n - ref.q)) / self.M
        F_c = f_ext + matvec(cd.C_x, xdot_f) + matvec(cd.F_x, xdot_f) + cd.g_x + matvec(cd.H_x, target)
        return _joint_torque(cd.J, F_c)
