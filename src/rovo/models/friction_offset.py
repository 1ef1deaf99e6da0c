r"""Any arm with smoothed Coulomb friction and a constant torque offset per joint: what identification adds.

A rigid-body model leaves out two torques that every real joint shows: dry
(Coulomb) friction and a constant offset (a torque sensor's or a motor
current's bias, an unmodelled spring's mean). :class:`FrictionOffset` wraps
any :class:`~rovo.models.base.ArmModel` and adds them to its dynamics,

.. math::

    H(q)\ddot q + C(q, \dot q)\dot q + F\dot q + g(q)
        + f_c \tanh(\dot q / v_s) + \tau_0 = \tau ,

with :math:`f_{c,j}` the Coulomb level (N·m), smoothed over the velocity
:math:`v_s` (``coulomb_velocity``, rad/s) so that the dynamics stay
differentiable, and :math:`\tau_{0,j}` the offset (N·m) — a constant torque
in the dynamics, so :meth:`FrictionOffset.fdyn` is the nominal forward
dynamics of :math:`\tau - f_c\tanh(\dot q/v_s) - \tau_0`. Both are linear
parameters, so the regressor (Property 5) gains a column
:math:`\mathrm{diag}(\tanh(\xi/v_s))` per joint for the Coulomb levels and a
column :math:`I` per joint for the offsets, and identification estimates
them like any other parameter (:mod:`rovo.identification`).

A model that already has Coulomb parameters (a URDF model's ``J.coulomb``,
with its own :math:`v_s`) keeps them, and only the offsets are added.
Parameters are named after the joints where the model names them
(``J.coulomb``, ``J.offset``), else by number (``coulomb1``, ``offset1``).
Everything else — kinematics, limits, joint names — is the nominal model's.
"""

from __future__ import annotations

import math

import numpy as np

from rovo.models.base import ArmModel

__all__ = ["FrictionOffset", "with_friction_offset"]


def _names(model) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The Coulomb and offset parameter names of ``model``'s joints."""
    joints = model.joint_names
    if joints:
        return tuple(f"{j}.coulomb" for j in joints), tuple(f"{j}.offset" for j in joints)
    n = range(1, model.n_dof + 1)
    return tuple(f"coulomb{k}" for k in n), tuple(f"offset{k}" for k in n)


class FrictionOffset(ArmModel):
    """``nominal`` with Coulomb friction and a torque offset per joint (module docstring).

    Parameters
    ----------
    nominal : ArmModel
        The rigid-body model, with ``theta``, ``param_names`` and
        ``regressor`` if the result is to be identified.
    coulomb : array_like, shape (n,), optional
        Coulomb levels :math:`f_c` (N·m, default 0); not for a model with
        Coulomb parameters of its own (set them in its ``theta``).
    offset : array_like, shape (n,), optional
        Offsets :math:`\\tau_0` (N·m, default 0).
    coulomb_velocity : float
        Smoothing velocity :math:`v_s` (rad/s), > 0; a model with its own
        Coulomb parameters uses its own.

    Attributes
    ----------
    nominal : ArmModel
        The wrapped model, with the nominal part of ``theta``.
    torque_noise_cov : ndarray, shape (n, n) or None
        Covariance of the torque the model does not explain (N·m)², set by
        :func:`rovo.models.load_identified` from the identification's
        residual: the process noise of a model-based estimator.
    """

    def __init__(self, nominal: ArmModel, *, coulomb=None, offset=None, coulomb_velocity: float = 0.05):
        if not isinstance(nominal, ArmModel):
            raise ValueError(f"nominal must be an ArmModel, got {type(nominal).__name__}")
        if isinstance(nominal, FrictionOffset):
            raise ValueError("nominal already has Coulomb friction and offsets")
        n = nominal.n_dof
        self.nominal = nominal
        self.name, self.n_dof = nominal.name, n
        own_names = tuple(nominal.param_names)
        coulomb_names, self.offset_names = _names(nominal)
        self.own_coulomb = not all(c in own_names for c in coulomb_names)
        self.coulomb_names = coulomb_names
        if self.own_coulomb:
            if not (isinstance(coulomb_velocity, (int, float)) and math.isfinite(coulomb_velocity) and coulomb_velocity > 0):
                raise ValueError(f"coulomb_velocity must be finite and > 0 (rad/s), got {coulomb_velocity!r}")
            self.coulomb_velocity = float(coulomb_velocity)
        else:
            if coulomb is not None:
                raise ValueError(f"{nominal.name!r} has Coulomb parameters of its own ({coulomb_names[0]}, ...): "
                                 "set them in its theta")
            self.coulomb_velocity = float(nominal.coulomb_velocity)
        self._fc = self._levels(coulomb, "coulomb") if self.own_coulomb else np.zeros(n)
        self._tau0 = self._levels(offset, "offset")
        self.torque_noise_cov = None
        self._update_point()

    def _levels(self, value, name: str) -> np.ndarray:
        if value is None:
            return np.zeros(self.n_dof)
        arr = np.asarray(value, dtype=float)
        if arr.shape[-1:] != (self.n_dof,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite with {self.n_dof} entries on its last axis, got {value!r}")
        return arr

    def _update_point(self) -> None:
        single = self._fc.ndim == 1 and self._tau0.ndim == 1
        self._fc_point = self._fc.tolist() if single else None
        self._tau0_point = self._tau0.tolist() if single else None
        self._has_coulomb = bool(np.any(self._fc != 0))

    # -- parameters -----------------------------------------------------------------
    @property
    def has_regressor(self) -> bool:
        """The added columns join the nominal model's regressor, if it has one."""
        return self.nominal.has_regressor

    @property
    def parameter_groups(self) -> dict[str, tuple[str, ...]]:
        """The nominal model's groups, with the added parameters in ``all`` and ``base`` and as ``coulomb``, ``offset``."""
        groups = dict(self.nominal.parameter_groups)
        added = tuple(self.coulomb_names) + tuple(self.offset_names)
        groups.update(all=tuple(self.param_names), base=tuple(groups["base"]) + tuple(n for n in added if n not in groups["base"]),
                      coulomb=tuple(self.coulomb_names), offset=tuple(self.offset_names))
        return groups

    @property
    def param_names(self) -> tuple[str, ...]:
        """The nominal model's parameters, then the Coulomb levels (if added here), then the offsets."""
        extra = self.coulomb_names if self.own_coulomb else ()
        return tuple(self.nominal.param_names) + extra + self.offset_names

    @property
    def unknown(self) -> tuple[str, ...]:
        """The nominal model's unknown parameters (those an adaptive law estimates)."""
        return self.nominal.unknown

    @property
    def nonnegative(self) -> tuple[str, ...]:
        """The nominal model's, and the Coulomb levels added here."""
        return self.nominal.nonnegative + (self.coulomb_names if self.own_coulomb else ())

    @property
    def theta(self) -> np.ndarray:
        parts = [np.asarray(self.nominal.theta, dtype=float)]
        batch = np.broadcast_shapes(parts[0].shape[:-1], self._fc.shape[:-1], self._tau0.shape[:-1])
        parts = [np.broadcast_to(parts[0], batch + parts[0].shape[-1:])]
        if self.own_coulomb:
            parts.append(np.broadcast_to(self._fc, batch + (self.n_dof,)))
        parts.append(np.broadcast_to(self._tau0, batch + (self.n_dof,)))
        return np.concatenate(parts, axis=-1)

    def with_theta(self, theta) -> "FrictionOffset":
        """The same arm with parameters ``theta`` (``(p,)`` or batched ``(..., p)``) in :attr:`param_names` order."""
        theta = np.asarray(theta, dtype=float)
        p0, n = len(self.nominal.param_names), self.n_dof
        if theta.shape[-1:] != (len(self.param_names),):
            raise ValueError(f"theta must have {len(self.param_names)} entries on its last axis, got shape {theta.shape}")
        new = object.__new__(FrictionOffset)
        new.__dict__.update(self.__dict__)
        new.nominal = self.nominal.with_theta(theta[..., :p0]) if p0 else self.nominal
        new._fc = theta[..., p0:p0 + n] if self.own_coulomb else self._fc
        new._tau0 = theta[..., -n:]
        new.torque_noise_cov = self.torque_noise_cov
        new._update_point()
        return new

    @property
    def coulomb(self) -> np.ndarray:
        """Coulomb level per joint (N·m): this model's, or the nominal model's own."""
        return (self._fc if self.own_coulomb else np.asarray(self.nominal.coulomb)).copy()

    @property
    def offset(self) -> np.ndarray:
        """Torque offset per joint (N·m)."""
        return self._tau0.copy()

    # -- the added torque -----------------------------------------------------------
    def added_torque(self, v) -> np.ndarray:
        r""":math:`f_c\tanh(\dot q/v_s) + \tau_0` (only the Coulomb levels added here), shape ``(..., n)``."""
        v = np.asarray(v, dtype=float)
        out = self._tau0 + np.zeros(v.shape)
        if self._has_coulomb:
            out = out + self._fc * np.tanh(v / self.coulomb_velocity)
        return out

    def _added_point(self, v) -> list[float]:
        if not self._has_coulomb:
            return self._tau0_point
        vs = self.coulomb_velocity
        return [o + c * math.tanh(x / vs) for o, c, x in zip(self._tau0_point, self._fc_point, v)]

    # -- dynamics -------------------------------------------------------------------
    def H(self, q):
        return self.nominal.H(q)

    def C(self, q, v):
        return self.nominal.C(q, v)

    def g(self, q):
        return self.nominal.g(q)

    @property
    def F(self) -> np.ndarray:
        return self.nominal.F

    @property
    def tau_max(self) -> np.ndarray:
        return self.nominal.tau_max

    def bias(self, q, v):
        return self.nominal.bias(q, v) + self.added_torque(v)

    def fdyn(self, q, v, tau):
        return self.nominal.fdyn(q, v, np.asarray(tau, dtype=float) - self.added_torque(v))

    def fdyn_point(self, q, v, tau):
        if self._tau0_point is None:
            return super().fdyn_point(q, v, tau)
        return self.nominal.fdyn_point(q, v, [t - e for t, e in zip(tau, self._added_point(v))])

    def fdyn_damped(self, q, v, tau, e):
        return self.nominal.fdyn_damped(q, v, np.asarray(tau, dtype=float) - self.added_torque(v), e)

    def fdyn_damped_point(self, q, v, tau, e):
        if self._tau0_point is None:
            return super().fdyn_damped_point(q, v, tau, e)
        return self.nominal.fdyn_damped_point(q, v, [t - a for t, a in zip(tau, self._added_point(v))], e)

    def inverse_dynamics(self, q, v, a):
        return self.nominal.inverse_dynamics(q, v, a) + self.added_torque(v)

    def _coulomb_slope(self, v) -> np.ndarray:
        r""":math:`\partial f_c\tanh(\dot q/v_s)/\partial\dot q = (f_c/v_s)(1 - \tanh^2(\dot q/v_s))` per joint."""
        v = np.asarray(v, dtype=float)
        return self._fc / self.coulomb_velocity * (1.0 - np.tanh(v / self.coulomb_velocity) ** 2)

    def _through_friction(self, jacobians):
        r"""The nominal Jacobians at :math:`\tau - f_c\tanh(\dot q/v_s) - \tau_0`, the chain rule applied to ``dv``.

        :math:`\ddot q = A(q, \dot q, \tau - c(\dot q))` gives
        :math:`\partial\ddot q/\partial\dot q = A_v - A_\tau\,\mathrm{diag}(c'(\dot q))`;
        the offset moves the point only.
        """
        dq, dv, dtau, v = jacobians
        if self._has_coulomb:
            dv = dv - dtau * self._coulomb_slope(v)[..., None, :]
        return dq, dv, dtau

    def fdyn_derivatives(self, q, v, tau):
        """Jacobians of :meth:`fdyn` (the nominal model's, through the added friction)."""
        shifted = np.asarray(tau, dtype=float) - self.added_torque(v)
        return self._through_friction((*self.nominal.fdyn_derivatives(q, v, shifted), v))

    def fdyn_damped_derivatives(self, q, v, tau, e):
        """Jacobians of :meth:`fdyn_damped` (the nominal model's, through the added friction)."""
        shifted = np.asarray(tau, dtype=float) - self.added_torque(v)
        return self._through_friction((*self.nominal.fdyn_damped_derivatives(q, v, shifted, e), v))

    def fdyn_damped_derivatives_point(self, q, v, tau, e):
        """One sample of :meth:`fdyn_damped_derivatives` with the damped acceleration, ``(a, dq, dv, dtau)``."""
        if self._tau0_point is None:
            return super().fdyn_damped_derivatives_point(q, v, tau, e)
        shifted = [t - a for t, a in zip(tau, self._added_point(v))]
        a, dq, dv, dtau = self.nominal.fdyn_damped_derivatives_point(q, v, shifted, e)
        return (a, *self._through_friction((dq, dv, dtau, v)))

    @property
    def friction_is_linear(self) -> bool:
        return self.nominal.friction_is_linear and not self._has_coulomb

    def friction_slope(self, v):
        v = np.asarray(v, dtype=float)
        out = self.nominal.friction_slope(v)
        return out + self._coulomb_slope(v) if self._has_coulomb else out

    def friction_slope_point(self, v):
        if self._fc_point is None:
            return self.friction_slope(np.asarray(v, dtype=float)).tolist()
        out = self.nominal.friction_slope_point(v)
        if not self._has_coulomb:
            return out
        vs = self.coulomb_velocity
        return [s + c / vs * (1.0 - math.tanh(x / vs) ** 2) for s, c, x in zip(out, self._fc_point, v)]

    @property
    def q_reference(self):
        return self.nominal.q_reference

    @property
    def q_min(self):
        return self.nominal.q_min

    @property
    def q_max(self):
        return self.nominal.q_max

    @property
    def has_kinematics(self) -> bool:
        return self.nominal.has_kinematics

    def jacobian(self, q):
        return self.nominal.jacobian(q)

    @property
    def joint_names(self):
        return self.nominal.joint_names

    def recipe(self) -> dict:
        """The nominal model's (the friction and offsets are parameters of ``model.json``)."""
        return self.nominal.recipe()

    def jacobian_dot(self, q, v):
        return self.nominal.jacobian_dot(q, v)

    # -- regressor (Property 5) -----------------------------------------------------
    def regressor(self, q, x, a, xi=None):
        r"""Regressor in :attr:`param_names`: the nominal one, then :math:`\mathrm{diag}(\tanh(\xi/v_s))`, then :math:`I`."""
        Y = np.asarray(self.nominal.regressor(q, x, a, xi))
        xi = np.asarray(x if xi is None else xi, dtype=float)
        eye = np.broadcast_to(np.eye(self.n_dof), Y.shape[:-1] + (self.n_dof,))
        parts = [Y]
        if self.own_coulomb:
            parts.append(np.broadcast_to(np.tanh(xi / self.coulomb_velocity), Y.shape[:-1])[..., :, None] * eye)
        parts.append(eye)
        return np.concatenate(parts, axis=-1)

    def split_regressor(self, q, x, a, xi=None):
        """The regressor split into known and unknown (the nominal model's unknown) columns, ``(Y_k, Y_u)``."""
        Y = self.regressor(q, x, a, xi)
        names = self.param_names
        unknown = [names.index(u) for u in self.unknown]
        known = [k for k in range(len(names)) if k not in unknown]
        return Y[..., known], Y[..., unknown]

    def __repr__(self) -> str:
        return f"<FrictionOffset {self.name!r}, {self.n_dof} joints, nominal {type(self.nominal).__name__}>"


def with_friction_offset(model: ArmModel, *, coulomb_velocity: float = 0.05) -> FrictionOffset:
    """``model`` with zero Coulomb friction and offsets added as parameters, ready to identify them (module docstring)."""
    if isinstance(model, FrictionOffset):
        return model
    return FrictionOffset(model, coulomb_velocity=coulomb_velocity)
