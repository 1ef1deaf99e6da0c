r"""Physically consistent body parameters by construction: a log-Cholesky parametrisation relative to a prior body.

A body's ten inertial parameters :math:`\pi = [m, mc, I]` are physically
realisable iff its pseudo-inertia :math:`J(\pi) \succ 0`
(:func:`rovo.identification.full_parameters.pseudo_inertia`; Wensing, Kim
and Slotine, 2017). Every positive definite :math:`J` is
:math:`J = UU^T` with :math:`U` upper triangular with a positive diagonal,
and Rucker and Wensing (2022) write :math:`U` with ten unconstrained
numbers :math:`\xi = (\alpha, d_1, d_2, d_3, s_{12}, s_{23}, s_{13}, t_1, t_2, t_3)`,

.. math::

    U(\xi) = e^{\alpha}\begin{bmatrix} e^{d_1} & s_{12} & s_{13} & t_1 \\
        0 & e^{d_2} & s_{23} & t_2 \\ 0 & 0 & e^{d_3} & t_3 \\ 0 & 0 & 0 & 1\end{bmatrix} .

Here the factor is taken *relative to a prior body* :math:`J_0 = U_0U_0^T`
(the URDF's): :math:`J(\xi) = U_0U(\xi)U(\xi)^TU_0^T`, so :math:`\xi = 0`
is the prior, every :math:`\xi` gives a consistent body, and
:math:`\|\xi\|^2` measures the distance from the prior in a unit-free way
(:math:`\alpha` is half the log of the mass ratio). A prior body whose
pseudo-inertia is singular (a URDF link given without rotational inertia)
is first made regular by the second moment of a small ball about its centre
of mass (:func:`regular_prior`).
"""

from __future__ import annotations

import numpy as np

from rovo.identification.full_parameters import pseudo_inertia

__all__ = ["PRIOR_BALL_RADIUS", "body_from_pseudo_inertia", "body_jacobian", "body_parameters", "min_eigenvalue",
           "regular_prior", "relative_factor", "upper_factor"]

#: Radius (m) of the ball whose second moment regularises a singular prior body.
PRIOR_BALL_RADIUS = 0.02
_REGULAR = 1e-9  # a prior body's smallest pseudo-inertia eigenvalue below this (kg m^2) is singular


def body_from_pseudo_inertia(J: np.ndarray) -> np.ndarray:
    """The ten parameters ``[m, mcx, mcy, mcz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`` of a pseudo-inertia ``J``."""
    S = J[:3, :3]
    I = np.trace(S) * np.eye(3) - S
    h = J[:3, 3]
    return np.array([J[3, 3], h[0], h[1], h[2], I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])


def min_eigenvalue(pi) -> float:
    """Smallest eigenvalue of the pseudo-inertia of ``pi`` (> 0 iff the body is physically realisable)."""
    return float(np.linalg.eigvalsh(pseudo_inertia(pi))[0])


def upper_factor(J: np.ndarray) -> np.ndarray:
    """The upper-triangular :math:`U` with :math:`UU^T = J` (``J`` positive definite)."""
    P = np.eye(4)[::-1]
    L = np.linalg.cholesky(P @ J @ P)
    return P @ L @ P


def relative_factor(xi) -> np.ndarray:
    r""":math:`U(\xi)` of the module docstring (:math:`U(0) = I`)."""
    a, d1, d2, d3, s12, s23, s13, t1, t2, t3 = xi
    U = np.array([[np.exp(d1), s12, s13, t1], [0.0, np.exp(d2), s23, t2], [0.0, 0.0, np.exp(d3), t3], [0.0, 0.0, 0.0, 1.0]])
    return np.exp(a) * U


def body_parameters(U0: np.ndarray, xi) -> np.ndarray:
    r"""The ten parameters of :math:`J = U_0U(\xi)U(\xi)^TU_0^T`."""
    U = U0 @ relative_factor(xi)
    return body_from_pseudo_inertia(U @ U.T)


def body_jacobian(U0: np.ndarray, xi, step: float = 1e-7) -> np.ndarray:
    r""":math:`\partial\pi/\partial\xi` (10 x 10) by central differences (the map is smooth and cheap)."""
    xi = np.asarray(xi, dtype=float)
    out = np.empty((10, 10))
    for k in range(10):
        e = np.zeros(10)
        e[k] = step
        out[:, k] = (body_parameters(U0, xi + e) - body_parameters(U0, xi - e)) / (2 * step)
    return out


def regular_prior(pi) -> tuple[np.ndarray, bool]:
    """``(pi, changed)``: the prior body, with a ball of :data:`PRIOR_BALL_RADIUS` added where it is singular.

    The ball's second moment :math:`m r^2/5` per axis about the centre of
    mass (its mass is the body's: only the rotational inertia grows).

    Raises
    ------
    ValueError
        If the body's mass is not > 0 or its pseudo-inertia has a negative
        eigenvalue (no physical prior to start from).
    """
    pi = np.asarray(pi, dtype=float)
    if not pi[0] > 0:
        raise ValueError(f"the prior body has mass {pi[0]:.4g} kg; a consistent fit needs a body with mass > 0")
    J = pseudo_inertia(pi)
    lowest = np.linalg.eigvalsh(J)[0]
    if lowest > _REGULAR:
        return pi, False
    if lowest < -_REGULAR:
        raise ValueError(f"the prior body is not physical (its pseudo-inertia has the eigenvalue {lowest:.3g})")
    add = np.zeros((4, 4))
    add[:3, :3] = pi[0] * PRIOR_BALL_RADIUS**2 / 5 * np.eye(3)
    return body_from_pseudo_inertia(J + add), True
