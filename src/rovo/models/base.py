r"""The model contract every arm in rovo satisfies.

A model describes the rigid-body dynamics (2.8) of an ``n``-joint arm,

.. math::

    H(q)\,\ddot q + C(q, \dot q)\,\dot q + F\,\dot q + g(q) = \tau ,

through pure functions of its state. Every function accepts leading batch
dimensions: ``q``, ``v``, ``tau`` are shaped ``(..., n)`` and matrices come
back shaped ``(..., n, n)``. ``C`` is the Christoffel-form Coriolis matrix, so
that Property 3, :math:`C(q, x)\xi = C(q, \xi)x`, and Property 4,
:math:`\dot H - 2C` skew-symmetric, hold.

Models that are linear in a parameter vector :math:`\theta` also provide the
regressor of Property 5 (2.14b),

.. math::

    Y(q, x, \xi, \psi)\,\theta = H(q)\psi + C(q, x)\xi + F\xi + g(q),

with ``param_names`` naming the entries of ``theta`` and ``unknown`` naming
the entries that an adaptive law estimates (the known/unknown split of 2.2).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


def matvec(M: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Batched matrix-vector product ``M @ x`` for ``(..., n, n)`` and ``(..., n)``."""
    return np.einsum("...ij,...j->...i", M, x)


class ArmModel(ABC):
    """Abstract base of the analytic and URDF models.

    Subclasses define :meth:`H`, :meth:`C`, :meth:`g`, the friction matrix
    :attr:`F` and the torque limits :attr:`tau_max`; forward and inverse
    dynamics follow from them (and may be overridden by faster closed forms).

    Attributes
    ----------
    name : str
        Registry name of the model.
    n_dof : int
        Number of joints ``n``.
    """

    name: str
    n_dof: int

    @abstractmethod
    def H(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix :math:`H(q)`, shape ``(..., n, n)``."""

    @abstractmethod
    def C(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Christoffel-form Coriolis matrix :math:`C(q, v)`, shape ``(..., n, n)``."""

    @abstractmethod
    def g(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque :math:`g(q)`, shape ``(..., n)``."""

    @property
    @abstractmethod
    def F(self) -> np.ndarray:
        """Viscous friction matrix :math:`F` (diagonal, N·m·s/rad), shape ``(n, n)``."""

    @property
    @abstractmethod
    def tau_max(self) -> np.ndarray:
        """Torque limits :math:`|\\tau_j| \\le \\tau_{max,j}` in N·m, shape ``(n,)``."""

    def bias(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Non-inertial torque :math:`C(q, v)v + Fv + g(q)`, shape ``(..., n)``."""
        return matvec(self.C(q, v), v) + v @ self.F.T + self.g(q)

    def fdyn(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        r"""Forward dynamics (3.1): :math:`\ddot q = H^{-1}(q)[\tau - C(q,v)v - Fv - g(q)]`.

        This is also the observer's :math:`\psi(q, \hat x, \tau)` of (3.2b) when
        called with the estimated velocity.
        """
        rhs = np.asarray(tau, dtype=float) - self.bias(q, v)
        return np.linalg.solve(self.H(q), rhs[..., None])[..., 0]

    def fdyn_point(self, q, v, tau) -> list[float]:
        """Forward dynamics of one sample, for a streaming loop.

        Takes and returns plain sequences of ``n`` floats. The default goes
        through :meth:`fdyn`; analytic models override it with a scalar
        closed form that avoids array overhead.
        """
        return self.fdyn(np.asarray(q), np.asarray(v), np.asarray(tau)).tolist()

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Torque :math:`H(q)a + C(q, v)v + Fv + g(q)` that produces acceleration ``a``."""
        return matvec(self.H(q), a) + self.bias(q, v)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}, {self.n_dof} joints>"
