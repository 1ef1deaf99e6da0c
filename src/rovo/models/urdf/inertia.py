r"""The ten inertial parameters of a body: change of frame, payloads, and Pinocchio inertias."""

from __future__ import annotations

import numpy as np

#: Names of Pinocchio's ten inertial parameters of a body, in its order.
INERTIAL_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


def _skew(p) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def _sym_to_params(I) -> np.ndarray:
    return np.array([I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])


def _params_to_sym(p) -> np.ndarray:
    return np.array([[p[0], p[1], p[3]], [p[1], p[2], p[4]], [p[3], p[4], p[5]]])


def _transform_params(pi, R, p) -> np.ndarray:
    r"""Ten inertial parameters of a body given in frame L, expressed in frame J with ``J ← L = (R, p)``.

    :math:`m' = m`, :math:`(mc)' = R\,mc + m p`,
    :math:`I'_O = R I_L R^T - S(R\,mc)S(p) - S(p)S(R\,mc) - m S(p)S(p)`
    (rotational inertia about the frame origins; linear in the parameters).
    """
    m, mc, I = pi[0], np.asarray(pi[1:4]), _params_to_sym(pi[4:])
    Rmc = R @ mc
    Sp, Sr = _skew(p), _skew(Rmc)
    I_new = R @ I @ R.T - Sr @ Sp - Sp @ Sr - m * Sp @ Sp
    return np.concatenate(([m], Rmc + m * p, _sym_to_params(I_new)))


def payload_parameters(mass: float, com=(0.0, 0.0, 0.0), inertia=None) -> np.ndarray:
    r"""The ten parameters :math:`\pi_p` of a payload, in the frame of the link that carries it.

    Parameters
    ----------
    mass : float
        Payload mass (kg).
    com : array_like, shape (3,)
        Its centre of mass in the link's frame (m).
    inertia : array_like, shape (3, 3), optional
        Rotational inertia about the centre of mass, in the link's axes
        (kg·m²; default zero, a point mass).

    Returns
    -------
    ndarray, shape (10,)
        :math:`[m, mc, I_O]` with :math:`I_O = I_c - m S(c)S(c)` about the
        link frame's origin (Pinocchio's order, :data:`INERTIAL_NAMES`).
    """
    c = np.asarray(com, dtype=float)
    Ic = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
    S = _skew(c)
    return np.concatenate(([mass], mass * c, _sym_to_params(Ic - mass * S @ S)))


def _inertia(pin, c):
    """A Pinocchio inertia from ten parameters; a massless body keeps its rotational inertia."""
    c = np.asarray(c, dtype=float)
    if abs(c.item(0)) < 1e-12:
        if np.any(np.abs(c[1:4]) > 1e-12):
            return pin.Inertia(0.0, np.full(3, np.nan), np.full((3, 3), np.nan))
        return pin.Inertia(0.0, np.zeros(3), _params_to_sym(c[4:]))
    return pin.Inertia.FromDynamicParameters(c)
