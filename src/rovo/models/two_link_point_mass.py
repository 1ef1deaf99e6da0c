r"""The two-link point-mass arm of thesis 2.2 (Fig. 2.3).

Masses :math:`m_1, m_2` at the distal ends of links :math:`l_1, l_2`, no
friction:

.. math::

    H = \begin{bmatrix} m_1l_1^2 + m_2(l_1^2 + l_2^2 + 2l_1l_2c_2) & m_2(l_2^2 + l_1l_2c_2) \\
                        m_2(l_2^2 + l_1l_2c_2) & m_2l_2^2 \end{bmatrix},\quad
    g = \begin{bmatrix} (m_1+m_2)gl_1c_1 + m_2gl_2c_{12} \\ m_2gl_2c_{12} \end{bmatrix}.

Two parameterisations are offered, both linear:

* ``"lumped"`` — the thesis's :math:`a = [m_1l_1^2, m_2l_1^2, m_2l_2^2,
  m_2l_1l_2, (m_1+m_2)gl_1, m_2gl_2]` with the 2 x 6 regressor of 2.2
  (its row 1, column 4 printed with :math:`+s_2`; the correct sign is
  :math:`-s_2`, since :math:`C\dot q` contributes
  :math:`-m_2l_1l_2s_2(2\dot\theta_1\dot\theta_2 + \dot\theta_2^2)`).
  Every entry but :math:`a_1` involves :math:`m_2`, so with 2.2's unknown
  payload mass only :math:`a_1` is known.
* ``"masses"`` — :math:`\theta = (m_1, m_2)` with lengths known and
  :math:`m_2` unknown: the known/unknown split :math:`Y_k a_k + Y_u a_u` of
  2.2. (The printed :math:`Y_k = [\ddot\theta_1 + gl_1c_1, 0]^T` lacks the
  factor :math:`l_1^2` on :math:`\ddot\theta_1`; with :math:`l_1 = 1` m the
  two agree.)

The thesis gives no numbers for this arm; the defaults are unit masses and
lengths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo._util.checks import choice
from rovo.models.parameterisation import LinearParameterisation
from rovo.models.planar_two_link import PlanarTwoLink


@dataclass(frozen=True)
class TwoLinkPointMassParams:
    """Parameters of the arm of 2.2 (units in the comments)."""

    m1: float = 1.0  # kg
    m2: float = 1.0  # kg
    l1: float = 1.0  # m
    l2: float = 1.0  # m
    gravity: float = 9.81  # m/s^2


def two_link_point_mass(
    params: TwoLinkPointMassParams = TwoLinkPointMassParams(), *, parameterisation: str = "lumped"
) -> PlanarTwoLink:
    """The arm of 2.2 in the ``"lumped"`` (a1..a6) or ``"masses"`` (m1, m2) parameters."""
    choice(parameterisation, "parameterisation", {"lumped", "masses"})
    m1, m2, l1, l2, gr = params.m1, params.m2, params.l1, params.l2, params.gravity
    # rows: alpha, beta, delta, epsilon, f1, f2, gamma1, gamma2
    if parameterisation == "lumped":
        names = ("m1*l1^2", "m2*l1^2", "m2*l2^2", "m2*l1*l2", "(m1+m2)*g*l1", "m2*g*l2")
        theta = [m1 * l1**2, m2 * l1**2, m2 * l2**2, m2 * l1 * l2, (m1 + m2) * gr * l1, m2 * gr * l2]
        matrix = np.zeros((8, 6))
        matrix[0, [0, 1, 2]] = 1.0  # alpha = a1 + a2 + a3
        matrix[1, 3] = matrix[2, 2] = matrix[3, 2] = 1.0  # beta = a4, delta = epsilon = a3
        matrix[6, 4] = matrix[7, 5] = 1.0  # gamma1 = a5, gamma2 = a6
        param = LinearParameterisation(names, np.array(theta), matrix, unknown=names[1:], nonnegative=names)
    else:
        matrix = np.zeros((8, 2))
        matrix[0] = [l1**2, l1**2 + l2**2]
        matrix[1, 1] = l1 * l2
        matrix[2, 1] = matrix[3, 1] = l2**2
        matrix[6] = [gr * l1, gr * l1]
        matrix[7, 1] = gr * l2
        param = LinearParameterisation(("m1", "m2"), np.array([m1, m2]), matrix, unknown=("m2",), nonnegative=("m1", "m2"))
    return PlanarTwoLink("two-link-point-mass", param, (np.inf, np.inf))
