r"""PUMA-560 joints 2 and 3 as a planar two-joint arm (thesis 3.5.1).

.. math::

    H = \begin{bmatrix} i_{m1} + h_0 + 2h_1c_2 & h_2 + h_1c_2 \\
                        h_2 + h_1c_2 & i_{m2} + h_2 \end{bmatrix},\quad
    C = h_1 s_2 \begin{bmatrix} -\dot q_2 & -(\dot q_1+\dot q_2) \\ \dot q_1 & 0 \end{bmatrix},

:math:`F = \mathrm{diag}(f_1, f_2)`, :math:`g = [g_1c_1 + g_2c_{12},\ g_2c_{12}]^T`.
The dynamic parameters are from the thesis's reference [6]; the friction
coefficients were identified by the thesis (integral recursive least squares).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo.models.parameterisation import LinearParameterisation
from rovo.models.planar_two_link import PlanarTwoLink


#: Middle of the thesis's PUMA test motion (3.10), deg: joint 1 moves between 90° and 0°, joint 2 between 0°
#: and 120°. The PUMA 2-DOF models take it as their ``q_reference``.
TEST_MOTION_MIDDLE_DEG = (45.0, 60.0)


@dataclass(frozen=True)
class Puma560TwoDofParams:
    """Parameters of 3.5.1 (units in the comments)."""

    h0: float = 2.08  # kg m^2
    h1: float = 0.373  # kg m^2
    h2: float = 0.336  # kg m^2
    g1: float = 37.2  # N m
    g2: float = 8.47  # N m
    i_m1: float = 4.71  # kg m^2, motor inertia reflected to joint 1
    i_m2: float = 0.83  # kg m^2, motor inertia reflected to joint 2
    f1: float = 27.6  # N m s/rad, viscous friction (identified, 3.5.1)
    f2: float = 4.54  # N m s/rad
    tau_max: tuple[float, float] = (156.0, 63.3)  # N m, 3.6.1
    q_reference_deg: tuple[float, float] = TEST_MOTION_MIDDLE_DEG  # deg, the model's q_reference


# Identifiable parameters: h0 and i_m1 enter only as a sum, and so do h2 and i_m2 in H22.
PARAM_NAMES = ("h0+i_m1", "h1", "h2", "h2+i_m2", "f1", "f2", "g1", "g2")


def puma560_2dof(params: Puma560TwoDofParams = Puma560TwoDofParams()) -> PlanarTwoLink:
    """The PUMA-560 2-DOF model of 3.5.1, parameterised by its eight lumped constants.

    Its ``theta`` is ``PARAM_NAMES``, which map one-to-one to the family's
    coefficients (alpha = h0 + i_m1, beta = h1, delta = h2, epsilon = h2 + i_m2,
    f1, f2, gamma1 = g1, gamma2 = g2), so the regressor is the coefficient
    regressor itself. Friction is the unknown part of the split, since the
    thesis identified f1, f2 from data.
    """
    p = params
    theta = np.array([p.h0 + p.i_m1, p.h1, p.h2, p.h2 + p.i_m2, p.f1, p.f2, p.g1, p.g2])
    param = LinearParameterisation(PARAM_NAMES, theta, np.eye(8), unknown=("f1", "f2"), nonnegative=("f1", "f2"))
    return PlanarTwoLink("puma560-2dof", param, p.tau_max, q_reference=np.deg2rad(p.q_reference_deg))
