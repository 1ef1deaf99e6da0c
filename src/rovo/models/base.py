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

**Capabilities.** Besides the dynamics, a model declares what the
estimators and tools may ask of it, each with a default here that a model
overrides where it knows better: the friction's slope and whether it is
linear (the stiff observer update), the damped forward dynamics
:math:`(H + \mathrm{diag}\,e)^{-1}[\tau - \text{bias}]`, the fastest friction
rate, a reference configuration and position limits, one-sample (``*_point``)
forms for a streaming loop, the inertia product :math:`H(q)a` and the
Jacobians of the forward dynamics (``fdyn_derivatives``,
``fdyn_damped_derivatives``: the extended Kalman filter; the default
raises), kinematics (:meth:`ArmModel.jacobian` and
:meth:`ArmModel.jacobian_dot`, which raise for a model without them;
:attr:`ArmModel.has_kinematics`), and whether the model is linear in named
parameters (:attr:`ArmModel.has_regressor`: the regressor of Property 5, from
:class:`~rovo.models.parameterisation.Parameterised`).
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
    joint_names : tuple of str or None
        The joints' names where the model has them (a URDF arm's); ``None``
        where they are known by their order only (the analytic models).
    param_names : tuple of str
        Names of the entries of :attr:`theta` (empty for a model without a
        linear parameterisation).
    theta : ndarray
        The model's parameter values, in :attr:`param_names` order.
    """

    name: str
    n_dof: int
    joint_names: tuple[str, ...] | None = None
    param_names: tuple[str, ...] = ()
    theta: np.ndarray = np.zeros(0)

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

    # --- capabilities (module docstring), with defaults -----------------------------

    def recipe(self) -> dict:
        """How to build this model again (``model.json``'s ``"nominal"``): ``{"model": NAME}``, rebuilt by name.

        URDF models give their file and the options they were loaded with;
        :func:`rovo.models.identified.nominal_source` refuses a name the
        catalogue does not know.
        """
        return {"model": self.name}

    @property
    def unknown(self) -> tuple[str, ...]:
        """Names of the parameters an adaptive law estimates (the known/unknown split of 2.2); none by default."""
        return ()

    @property
    def nonnegative(self) -> tuple[str, ...]:
        """Names of the parameters that are >= 0 in any physical arm (friction, motor inertia, masses); none by default.

        Identification keeps them there, and :func:`rovo.models.load_identified`
        refuses a model file that breaks it.
        """
        return ()

    @property
    def q_reference(self) -> np.ndarray:
        """A representative configuration (rad): where rates are evaluated and motions are centred (default 0)."""
        return np.zeros(self.n_dof)

    @property
    def q_min(self) -> np.ndarray:
        """Lower position limits (rad), ``-inf`` where there is none."""
        return np.full(self.n_dof, -np.inf)

    @property
    def q_max(self) -> np.ndarray:
        """Upper position limits (rad), ``+inf`` where there is none."""
        return np.full(self.n_dof, np.inf)

    @property
    def friction_is_linear(self) -> bool:
        """True if the friction torque is :math:`Fv` (its slope is the constant ``diag(F)``)."""
        return True

    def friction_slope(self, v) -> np.ndarray:
        r"""Diagonal of :math:`\partial(\text{friction})/\partial v` at ``v`` (N·m·s/rad), shape ``(..., n)``."""
        return np.broadcast_to(np.diagonal(self.F), np.shape(v)).copy()

    def friction_slope_point(self, v) -> list[float]:
        """:meth:`friction_slope` of one sample, as a list."""
        return self.friction_slope(np.asarray(v, dtype=float)).tolist()

    def fdyn_damped(self, q, v, tau, e) -> np.ndarray:
        r""":math:`(H(q) + \mathrm{diag}(e))^{-1}[\tau - \text{bias}(q, v)]`: forward dynamics with ``e`` (kg·m²) added to the motor inertia."""
        e = np.asarray(e, dtype=float)
        H = self.H(q) + e[..., :, None] * np.eye(self.n_dof)
        rhs = np.asarray(tau, dtype=float) - self.bias(q, v)
        return np.linalg.solve(H, rhs[..., None])[..., 0]

    def fdyn_damped_point(self, q, v, tau, e) -> list[float]:
        """:meth:`fdyn_damped` of one sample (plain sequences in and out)."""
        return self.fdyn_damped(*(np.asarray(x, dtype=float) for x in (q, v, tau, e))).tolist()

    @property
    def damping_rate(self) -> float:
        r"""Spectral radius of :math:`H^{-1}(q_{ref})S_0` (1/s), :math:`S_0` the friction slope at rest.

        The fastest rate of the friction's velocity-linear part; an explicit
        observer update diverges once Δ times it exceeds 2
        (:func:`rovo.observers.reduced_order.stiffness`).
        """
        S = self.friction_slope(np.zeros(self.n_dof))
        M = np.linalg.solve(self.H(self.q_reference), S[..., None, :] * np.eye(self.n_dof))
        return float(np.max(np.abs(np.linalg.eigvals(M))))

    def inertia_product(self, q, a) -> np.ndarray:
        r""":math:`H(q)\,a` (N·m for ``a`` in rad/s²), shape ``(..., n)``: the derivative :math:`\partial\tau/\partial\ddot q` of the inverse dynamics applied to ``a``."""
        return matvec(self.H(q), np.asarray(a, dtype=float))

    def inertia_product_point(self, q, a) -> list[float]:
        """:meth:`inertia_product` of one sample (plain sequences in and out)."""
        return self.inertia_product(np.asarray(q, dtype=float), np.asarray(a, dtype=float)).tolist()

    def fdyn_derivatives(self, q, v, tau) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""Jacobians of the forward dynamics :math:`\ddot q = H^{-1}[\tau - \text{bias}(q, v)]`.

        Returns ``(dq, dv, dtau)``, each of shape ``(..., n, n)`` with
        ``[..., i, j]`` the derivative of :math:`\ddot q_i` with respect to
        :math:`q_j`, :math:`v_j`, :math:`\tau_j`:

        .. math::

            \frac{\partial\ddot q}{\partial q_j} = -H^{-1}\Big[\frac{\partial\,\text{bias}}{\partial q_j}
                + \frac{\partial H}{\partial q_j}\ddot q\Big],\quad
            \frac{\partial\ddot q}{\partial v} = -H^{-1}\frac{\partial\,\text{bias}}{\partial v},\quad
            \frac{\partial\ddot q}{\partial\tau} = H^{-1}.

        Models provide them in closed form or by their dynamics library (never
        by finite differences); the default raises ``ValueError`` naming the model.
        """
        raise ValueError(
            f"model {self.name!r} ({type(self).__name__}) has no forward-dynamics derivatives (fdyn_derivatives): "
            "the extended Kalman filter needs them; use an analytic planar arm, the servo or a URDF model"
        )

    def fdyn_damped_derivatives(self, q, v, tau, e) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""Jacobians of :meth:`fdyn_damped`, :math:`\tilde a = (H + E)^{-1}[\tau - \text{bias}]` with :math:`E = \mathrm{diag}(e)` held.

        Returns ``(dq, dv, dtau)`` as :meth:`fdyn_derivatives`. The default
        takes :meth:`fdyn_derivatives` at the torque
        :math:`\tau' = \tau - E\tilde a`, whose undamped acceleration is
        :math:`\tilde a`: differentiating :math:`(H + E)\tilde a = \tau - \text{bias}`
        gives :math:`\partial\tilde a = (I + H^{-1}E)^{-1}\,\partial\ddot q|_{\tau'}`
        for the :math:`q` and :math:`v` Jacobians and
        :math:`(H + E)^{-1} = (I + H^{-1}E)^{-1}H^{-1}` for the torque one.
        """
        e = np.asarray(e, dtype=float)
        a = self.fdyn_damped(q, v, tau, e)
        dq, dv, dtau = self.fdyn_derivatives(q, v, np.asarray(tau, dtype=float) - e * a)
        W = np.eye(self.n_dof) + dtau * e[..., None, :]
        return tuple(np.linalg.solve(W, J) for J in (dq, dv, dtau))

    def fdyn_damped_derivatives_point(self, q, v, tau, e) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One sample: ``(a, dq, dv, dtau)``, the damped acceleration and its Jacobians (:meth:`fdyn_damped_derivatives`).

        A model may return views of its own scratch arrays, valid until its
        next one-sample call (the URDF model does); copy them to keep them.
        """
        args = [np.asarray(x, dtype=float) for x in (q, v, tau, e)]
        return (self.fdyn_damped(*args),) + tuple(self.fdyn_damped_derivatives(*args))

    @property
    def unknown_point_form(self) -> "UnknownPointForm | None":
        """A one-sample form of the dynamics in the unknown parameters, for a fast adaptive streaming loop, or ``None``.

        The planar two-joint family (:class:`rovo.models.planar_two_link.PlanarPointForm`)
        and URDF arms (:class:`rovo.models.urdf.point_form.UrdfPointForm`)
        have one; the default is ``None`` (the adaptive observer then takes
        its generic array path).
        """
        return None

    @property
    def has_kinematics(self) -> bool:
        """True if the model has a task-space Jacobian (:meth:`jacobian`)."""
        return False

    def jacobian(self, q) -> np.ndarray:
        """Task-space Jacobian :math:`J(q)`; a model without kinematics raises ``ValueError``."""
        raise ValueError(f"model {self.name!r} has no kinematics (no jacobian): contact forces cannot be mapped to its joints")

    def jacobian_dot(self, q, v) -> np.ndarray:
        r""":math:`\dot J(q, \dot q)`; a model without kinematics raises ``ValueError``."""
        raise ValueError(f"model {self.name!r} has no kinematics (no jacobian_dot)")

    @property
    def has_regressor(self) -> bool:
        """True if the model is linear in named parameters (Property 5, (2.14)).

        Such a model derives from :class:`~rovo.models.parameterisation.Parameterised`
        and has ``param_names``, ``theta``, ``unknown``, ``regressor``,
        ``split_regressor`` and ``with_theta``.
        """
        return False

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Torque :math:`H(q)a + C(q, v)v + Fv + g(q)` that produces acceleration ``a``."""
        return matvec(self.H(q), a) + self.bias(q, v)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}, {self.n_dof} joints>"


class UnknownPointForm(ABC):
    r"""The dynamics of one sample as functions of the unknown parameters :math:`a`, for the adaptive observer's loop.

    What one update of (4.9)–(4.10) asks of the model, on plain sequences of
    floats: :math:`\hat\psi` at the estimated parameters with the unknown
    columns :math:`Y_u` of the regressor (2.14a) there, the product
    :math:`Y_u^T w` and the projection's test :math:`\hat H(q) \succ 0`;
    where the update is semi-implicit (a stiff arm), the friction's slope and
    the damped solve as well. The parameters enter through
    :meth:`coefficients`, computed once per accepted estimate and reused by
    every call until the next one.
    """

    n_unknown: int

    @abstractmethod
    def coefficients(self, a):
        """What :meth:`psi_and_regressor` and :meth:`inertia_positive` need of the parameter estimate ``a`` (opaque to the caller)."""

    @abstractmethod
    def psi_and_regressor(self, c, q, x, tau):
        r""":math:`\hat\psi` and :math:`Y_u(q, x, \hat\psi)`: the two model terms of (4.9), (4.10) at sample i-1.

        :math:`\hat\psi` is the forward dynamics (3.1) at the estimated
        velocity ``x`` with the model of :meth:`coefficients` ``c``;
        :math:`Y_u` the columns of the regressor (2.14a) that multiply the
        unknown parameters (``n`` rows).
        """

    @abstractmethod
    def regressor_product(self, Y, w) -> list[float]:
        """:math:`Y^T w` for a ``Y`` of :meth:`psi_and_regressor` (or its rows as lists) and ``n`` floats ``w``."""

    @abstractmethod
    def inertia_positive(self, c, q) -> bool:
        r"""True if :math:`\hat H(q) \succ 0` with the model of :meth:`coefficients` ``c`` (False if not finite)."""

    @abstractmethod
    def friction_slope(self, c, x) -> list[float]:
        r"""Diagonal of :math:`\partial(\text{friction})/\partial v` at ``x`` with the model of ``c``: :math:`S` of the semi-implicit update."""

    @abstractmethod
    def damped_psi(self, c, q, x, tau, e) -> list[float]:
        r""":math:`(\hat H(q) + \mathrm{diag}(e))^{-1}[\tau - \hat b(q, x)]` with the model of ``c``: the solve of the semi-implicit update.

        The estimated model's ``fdyn_damped_point``
        (:func:`~rovo.observers.reduced_order.semi_implicit_point`).
        """
