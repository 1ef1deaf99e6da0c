r"""Cartesian-space dynamics of an arm with kinematics, thesis (2.12).

For a square, non-singular Jacobian :math:`J(q)`:

.. math::

    H_x = J^{-T}HJ^{-1}, \quad C_x = J^{-T}[C - HJ^{-1}\dot J]J^{-1}, \quad
    F_x = J^{-T}FJ^{-1}, \quad g_x = J^{-T}g,

so that :math:`H_x\ddot x + C_x\dot x + F_x\dot x + g_x = J^{-T}\tau - F_{ext}`
with :math:`\dot x = J\dot q`. Property 8: :math:`\dot H_x - 2C_x` is
skew-symmetric. The model needs ``jacobian(q)`` and ``jacobian_dot(q, v)``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class CartesianDynamics(NamedTuple):
    """:math:`H_x, C_x, F_x, g_x` at one state, plus :math:`J` (all batched)."""

    H_x: np.ndarray
    C_x: np.ndarray
    F_x: np.ndarray
    g_x: np.ndarray
    J: np.ndarray


def cartesian_dynamics(model, q, v) -> CartesianDynamics:
    """The Cartesian quantities (2.12) at ``(q, v)``; ``C_x`` is :math:`C_x(q, v)`."""
    J = model.jacobian(q)
    J_inv = np.linalg.inv(J)
    J_inv_T = np.swapaxes(J_inv, -1, -2)
    H = model.H(q)
    H_x = J_inv_T @ H @ J_inv
    C_x = J_inv_T @ (model.C(q, v) - H @ J_inv @ model.jacobian_dot(q, v)) @ J_inv
    F_x = J_inv_T @ model.F @ J_inv
    g_x = np.einsum("...ij,...j->...i", J_inv_T, model.g(q))
    return CartesianDynamics(H_x, C_x, F_x, g_x, J)
