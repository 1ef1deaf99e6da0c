r"""Linear parameterisations: physical parameters mapped to a model's coefficients.

The dynamics of a rigid arm are linear in a set of lumped coefficients
:math:`c` (Property 5). Physical parameter sets — the thesis's
:math:`a = [m_1 l_1^2, \dots]` of 2.2, the masses :math:`(m_1, m_2)` of its
known/unknown split, the :math:`a_1 \dots a_9` of 4.4.1 — enter those
coefficients linearly, :math:`c = M\theta`. So one coefficient regressor
:math:`Y_c` serves every parameterisation, :math:`Y_\theta = Y_c M`, and the
known/unknown split of 2.2 is a column selection of :math:`Y_\theta`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LinearParameterisation:
    """Coefficients ``c = matrix @ theta`` of a model in named parameters.

    Parameters
    ----------
    names : tuple of str
        Names of the entries of ``theta``.
    theta : ndarray, shape (p,)
        Nominal (true) parameter values, in the units the model documents.
    matrix : ndarray, shape (n_coef, p)
        Constant map from ``theta`` to the model's lumped coefficients.
    unknown : tuple of str
        Names of the parameters an adaptive law treats as unknown; the rest
        are known.
    payload_mass : str, optional
        Name of the parameter that is a point mass (kg) at a point the
        model fixes, so that a payload there adds its mass to it
        (:func:`rovo.models.add_payload`); ``None`` if there is none.
    nonnegative : tuple of str
        Names of the parameters that are >= 0 in any physical arm (masses,
        friction coefficients, motor inertias).
    """

    names: tuple[str, ...]
    theta: np.ndarray
    matrix: np.ndarray
    unknown: tuple[str, ...] = ()
    payload_mass: str | None = None
    nonnegative: tuple[str, ...] = ()

    def __post_init__(self):
        theta = np.asarray(self.theta, dtype=float)
        matrix = np.asarray(self.matrix, dtype=float)
        if theta.shape != (len(self.names),):
            raise ValueError(f"theta must have one entry per name ({len(self.names)}), got {theta.shape}")
        if matrix.ndim != 2 or matrix.shape[1] != len(self.names):
            raise ValueError(f"matrix must be (n_coef, {len(self.names)}), got {matrix.shape}")
        for label, subset in (("unknown", self.unknown), ("nonnegative", self.nonnegative)):
            missing = set(subset) - set(self.names)
            if missing:
                raise ValueError(f"{label} names {sorted(missing)} are not parameters {self.names}")
        if self.payload_mass is not None and self.payload_mass not in self.names:
            raise ValueError(f"payload_mass {self.payload_mass!r} is not a parameter {self.names}")
        object.__setattr__(self, "theta", theta)
        object.__setattr__(self, "matrix", matrix)

    @property
    def unknown_index(self) -> np.ndarray:
        """Indices of the unknown parameters in ``theta``."""
        return np.array([self.names.index(u) for u in self.unknown], dtype=int)

    @property
    def known_index(self) -> np.ndarray:
        """Indices of the known parameters in ``theta``."""
        return np.array([i for i, n in enumerate(self.names) if n not in self.unknown], dtype=int)

    def coefficients(self, theta: np.ndarray | None = None) -> np.ndarray:
        """Lumped coefficients ``matrix @ theta`` (``theta`` may be batched, ``(..., p)``)."""
        theta = self.theta if theta is None else np.asarray(theta, dtype=float)
        return theta @ self.matrix.T

    def with_unknown(self, theta_unknown: np.ndarray) -> np.ndarray:
        """Full ``theta`` with its unknown entries replaced (batched, ``(..., p_u)``)."""
        theta_unknown = np.asarray(theta_unknown, dtype=float)
        full = np.broadcast_to(self.theta, theta_unknown.shape[:-1] + self.theta.shape).copy()
        full[..., self.unknown_index] = theta_unknown
        return full


class Parameterised(ABC):
    r"""Mixin of the models linear in named parameters (Property 5), through ``self.parameterisation``.

    A parameterised model has a :class:`LinearParameterisation` as
    ``parameterisation`` and its current values as ``theta``, and supplies two
    things of its own: the regressor in its lumped coefficients
    (:meth:`coefficient_regressor`) and a copy of itself with other parameters
    (:meth:`with_theta`). The regressor (2.14) in :math:`\theta`,
    :math:`Y_\theta = Y_c M`, and its known/unknown split (2.2) follow here,
    the same for every model.
    """

    parameterisation: LinearParameterisation
    theta: np.ndarray

    @property
    def has_regressor(self) -> bool:
        """A parameterised model has the regressor of Property 5."""
        return True

    @property
    def param_names(self) -> tuple[str, ...]:
        """Names of the entries of :attr:`theta`."""
        return self.parameterisation.names

    @property
    def unknown(self) -> tuple[str, ...]:
        """Names of the parameters an adaptive law estimates (the known/unknown split of 2.2)."""
        return self.parameterisation.unknown

    @property
    def nonnegative(self) -> tuple[str, ...]:
        """Names of the parameters that are >= 0 in any physical arm (:attr:`LinearParameterisation.nonnegative`)."""
        return self.parameterisation.nonnegative

    @property
    def parameter_groups(self) -> dict[str, tuple[str, ...]]:
        """Named sets of parameters, for selecting what to identify: ``all`` and ``base`` (both every parameter here)."""
        return {"all": self.param_names, "base": self.param_names}

    @abstractmethod
    def coefficient_regressor(self, q, x, a, xi=None) -> np.ndarray:
        r"""Regressor in the model's lumped coefficients :math:`c`: :math:`Y_c c = Ha + C(q, x)\xi + F\xi + g`.

        Shape ``(..., n, n_coef)``; ``xi`` defaults to ``x`` (form 2.14a).
        """

    @abstractmethod
    def with_theta(self, theta):
        """The same model with parameters ``theta``."""

    def regressor(self, q, x, a, xi=None) -> np.ndarray:
        r"""Regressor (2.14) in :attr:`theta`: :math:`Y\theta = Ha + C(q, x)\xi + F\xi + g(q)`.

        Shape ``(..., n, p)``; ``xi`` defaults to ``x`` (form 2.14a, else 2.14b).
        """
        return self.coefficient_regressor(q, x, a, xi) @ self.parameterisation.matrix

    def split_regressor(self, q, x, a, xi=None) -> tuple[np.ndarray, np.ndarray]:
        """The regressor split into its known and unknown columns, ``(Y_k, Y_u)`` (2.2)."""
        Y = self.regressor(q, x, a, xi)
        p = self.parameterisation
        return Y[..., p.known_index], Y[..., p.unknown_index]
