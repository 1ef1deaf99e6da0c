r"""PUMA-560 joints 2–3 with an unknown payload, thesis 4.4.1.

The same planar structure as 3.5.1 with the mass :math:`a_9 = m_3` of the
last link (joints 4–6 held fixed) treated as unknown:

.. math::

    H = \begin{bmatrix} a_1 + 2a_2c_2 + (p_1 + 2p_2c_2)a_9 & (a_3 + a_2c_2) + (p_3 + p_2c_2)a_9 \\
                        (a_3 + a_2c_2) + (p_3 + p_2c_2)a_9 & a_7 + p_3a_9 \end{bmatrix},

:math:`C = s_2(a_2 + p_2a_9)[[-\dot q_2, -(\dot q_1 + \dot q_2)], [\dot q_1, 0]]`,
:math:`F = \mathrm{diag}(a_4, a_8)`,
:math:`g = [a_5c_1 + a_6c_{12} + (p_4c_1 + p_5c_{12})a_9,\ a_6c_{12} + p_5c_{12}a_9]^T`.

In the family's coefficients: :math:`\alpha = a_1 + p_1a_9`,
:math:`\beta = a_2 + p_2a_9`, :math:`\delta = a_3 + p_3a_9`,
:math:`\varepsilon = a_7 + p_3a_9`, :math:`f = (a_4, a_8)`,
:math:`\gamma_1 = a_5 + p_4a_9`, :math:`\gamma_2 = a_6 + p_5a_9`; the regressor
split gives the printed :math:`Y_k` (2 x 8) and :math:`Y_u` (2 x 1). The
printed :math:`Y_k` has :math:`c_2` in row 1, column 5, where :math:`a_5`
multiplies :math:`c_1`. With :math:`a_9 = 1.25` kg the model agrees with 3.5.1
to about 2 %.

:math:`a_9` multiplies :math:`p_1 \dots p_5`, the coefficients of a point mass
at the last link's centre of mass (:math:`p_1 \approx l^2 + r^2`,
:math:`p_2 \approx lr`, :math:`p_3 = r^2`, :math:`p_4 \approx gl`,
:math:`p_5 = gr` with :math:`l \approx r \approx 0.43` m), so a payload held
there adds its mass to :math:`a_9` (:func:`rovo.models.add_payload`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo.models.parameterisation import LinearParameterisation
from rovo.models.planar_two_link import PlanarTwoLink
from rovo.models.puma560_2dof import TEST_MOTION_MIDDLE_DEG


@dataclass(frozen=True)
class Puma560PayloadParams:
    """Parameters of 4.4.1 (units in the comments)."""

    a1: float = 6.33  # kg m^2
    a2: float = 0.14  # kg m^2
    a3: float = 0.11  # kg m^2
    a4: float = 27.6  # N m s/rad (printed Kgm/s)
    a5: float = 31.9  # N m
    a6: float = 3.30  # N m
    a7: float = 0.94  # kg m^2
    a8: float = 4.54  # N m s/rad
    a9: float = 1.25  # kg, payload (last-link) mass: the unknown parameter
    p1: float = 0.37  # m^2
    p2: float = 0.18  # m^2
    p3: float = 0.18  # m^2
    p4: float = 4.23  # m/s^2
    p5: float = 4.15  # m/s^2
    tau_max: tuple[float, float] = (156.0, 63.3)  # N m, 3.6.1
    q_reference_deg: tuple[float, float] = TEST_MOTION_MIDDLE_DEG  # deg, the model's q_reference


def puma560_payload(params: Puma560PayloadParams = Puma560PayloadParams()) -> PlanarTwoLink:
    """The PUMA-560 2-DOF model of 4.4.1, ``theta = (a1, ..., a9)`` with ``a9`` unknown."""
    p = params
    names = tuple(f"a{k}" for k in range(1, 10))
    theta = np.array([p.a1, p.a2, p.a3, p.a4, p.a5, p.a6, p.a7, p.a8, p.a9])
    # rows: alpha, beta, delta, epsilon, f1, f2, gamma1, gamma2; columns a1..a9
    matrix = np.zeros((8, 9))
    for row, (col, payload) in enumerate([(0, p.p1), (1, p.p2), (2, p.p3), (6, p.p3), (3, 0.0), (7, 0.0), (4, p.p4), (5, p.p5)]):
        matrix[row, col] = 1.0
        matrix[row, 8] = payload
    param = LinearParameterisation(names, theta, matrix, unknown=("a9",), payload_mass="a9",
                                   nonnegative=("a4", "a8", "a9"))  # the viscous frictions and the payload mass
    return PlanarTwoLink("puma560-2dof-payload", param, p.tau_max, q_reference=np.deg2rad(p.q_reference_deg))
