r"""An arm driven through a transmission: rotor inertia and motor friction reflected to the joints.

A geared arm's motors add inertia and friction on the *motor* side of its
transmission (:mod:`rovo.models.transmission`). With the motor velocities in
joint-equivalent units :math:`w = T\dot q`, the dynamics of the links
(``nominal``, any :class:`~rovo.models.base.ArmModel`, a URDF arm) become

.. math::

    \big[H_{links}(q) + T^T\mathrm{diag}(I_a)T\big]\ddot q + C(q, \dot q)\dot q + g(q)
        + F_{links}(\dot q) + T^T\big[f_v \circ w + f_c \circ \tanh(w / v_s)\big] + \tau_0 = \tau ,

per motor :math:`k` a rotor inertia :math:`I_{a,k}` (kg·m²), a viscous
coefficient :math:`f_{v,k}` (N·m·s/rad) and a Coulomb level :math:`f_{c,k}`
(N·m) smoothed over :math:`v_s` (``coulomb_velocity``, rad/s), all in
joint-equivalent units (:mod:`rovo.models.transmission`), and per joint a
torque offset :math:`\tau_{0,j}` (N·m). A coupled motor (one that turns with
two joints) makes the rotor inertia and the friction matrices non-diagonal:
motor 6 of a wrist that turns with :math:`\dot q_5 + \dot q_6` adds
:math:`I_{a,6}` to :math:`H_{55}, H_{56}, H_{66}`. The rotor term is
constant, so :math:`\dot H - 2C` stays skew-symmetric and the regressor of
Property 5 gains one column per drive parameter: for motor :math:`k`,
:math:`T_k^T (T\ddot q)_k` (rotor inertia), :math:`T_k^T w_k` (viscous),
:math:`T_k^T\tanh(w_k/v_s)` (Coulomb), with :math:`T_k` the row :math:`k` of
:math:`T`; and :math:`I` for the offsets.

**What the estimators ask of it.** The forward dynamics solve with the full
:math:`H`; the Jacobians of the forward dynamics (the extended Kalman
filter) come from the links' inverse-dynamics derivatives (Pinocchio's for a
URDF arm) and the exact friction Jacobian
:math:`S(\dot q) = T^T\mathrm{diag}(f_v + f_c(1 - \tanh^2(w/v_s))/v_s)T`.
The semi-implicit observer update takes a *diagonal* friction slope
(:meth:`ArmModel.friction_slope`); :math:`S` is not diagonal, so the slope
given is its Gershgorin bound, the row sums of :math:`|S|` (plus the links'
own diagonal), which keeps the update implicit in the stiff coupled
direction; :attr:`TransmissionArm.damping_rate` uses the whole :math:`S`.
"""

from __future__ import annotations

import math

import numpy as np

from rovo.models.base import ArmModel
from rovo.models.transmission import Transmission

__all__ = ["DRIVE_PARAMETERS", "TransmissionArm", "bodies_from_urdf"]

#: The drive parameters of each motor, in the order of ``param_names``.
DRIVE_PARAMETERS = ("rotor_inertia", "viscous", "coulomb")


def bodies_from_urdf(path, *, armature=0.0, **options):
    r"""The links of a URDF arm for a :class:`TransmissionArm`, with joint-side ``armature`` (default 0).

    :func:`rovo.models.from_urdf` refuses an arm whose mass matrix is
    singular (a last link without inertia about its axis) unless it gets an
    armature; driven through a transmission, the rotor inertia supplies it,
    and :class:`TransmissionArm` checks the whole :math:`H` instead. So the
    links are loaded with a placeholder armature of 1 kg·m², which is then
    set to ``armature`` (its entries of ``theta``).
    """
    from rovo.models.catalogue import from_urdf

    arm = from_urdf(path, armature=1.0, **options)
    n = arm.n_dof
    values = np.broadcast_to(np.asarray(armature, dtype=float), (n,))
    if not np.all(np.isfinite(values)) or np.any(values < 0):
        raise ValueError(f"armature must be >= 0 and finite on every joint, got {values.tolist()}")
    theta = np.array(arm.theta, dtype=float)
    names = list(arm.param_names)
    for joint, value in zip(arm.joint_names, values):
        theta[names.index(f"{joint}.armature")] = value
    return arm.with_theta(theta)


def _links(name: str) -> property:
    """A property that is the links' (``nominal``'s) own: limits, joints, the reference configuration."""
    return property(lambda self: getattr(self.nominal, name), doc=f"The links' ``{name}``.")


def _links_function(name: str, doc: str):
    """A method that is the links' own (``nominal``'s)."""

    def method(self, *args):
        return getattr(self.nominal, name)(*args)

    method.__name__, method.__doc__ = name, doc
    return method


def _drive_names(n: int) -> tuple[str, ...]:
    return tuple(f"motor{k}.{p}" for p in DRIVE_PARAMETERS for k in range(1, n + 1))


class TransmissionArm(ArmModel):
    """``nominal``'s links driven through ``transmission`` (module docstring).

    Parameters
    ----------
    nominal : ArmModel
        The links (one parameter set); for identification one with a
        regressor (a URDF arm).
    transmission : Transmission
        The transmission, with as many joints as ``nominal``.
    rotor_inertia, viscous, coulomb : array_like, shape (n,), optional
        Drive parameters per motor, joint-equivalent units (default 0), >= 0.
    offset : array_like, shape (n,), optional
        Torque offsets per joint (N·m, default 0).
    coulomb_velocity : float
        :math:`v_s` (rad/s, joint-equivalent), > 0.

    Attributes
    ----------
    torque_noise_cov : ndarray, shape (n, n) or None
        Covariance (N·m)² of the torque the model does not explain, set by
        :func:`rovo.models.load_identified`.
    """

    def __init__(self, nominal: ArmModel, transmission: Transmission, *, rotor_inertia=None, viscous=None, coulomb=None,
                 offset=None, coulomb_velocity: float = 0.05):
        if not isinstance(nominal, ArmModel) or isinstance(nominal, TransmissionArm):
            raise ValueError(f"nominal must be an ArmModel of the links, got {type(nominal).__name__}")
        if not isinstance(transmission, Transmission):
            raise ValueError(f"transmission must be a rovo.models.transmission.Transmission, got {type(transmission).__name__}")
        if np.ndim(nominal.theta) > 1:
            raise ValueError("nominal must have one parameter set (its theta is batched)")
        transmission.check_joints(nominal.joint_names or None)
        if transmission.n != nominal.n_dof:
            raise ValueError(f"transmission has {transmission.n} joints but {nominal.name!r} has {nominal.n_dof}")
        if not (isinstance(coulomb_velocity, (int, float)) and math.isfinite(coulomb_velocity) and coulomb_velocity > 0):
            raise ValueError(f"coulomb_velocity must be finite and > 0 (rad/s), got {coulomb_velocity!r}")
        self.nominal, self.transmission = nominal, transmission
        self.name, self.n_dof = nominal.name, nominal.n_dof
        self.coulomb_velocity = float(coulomb_velocity)
        self.torque_noise_cov = None
        drive = [self._levels(v, k) for v, k in ((rotor_inertia, "rotor_inertia"), (viscous, "viscous"), (coulomb, "coulomb"))]
        self._set(np.concatenate(drive + [self._levels(offset, "offset", signed=True)]))

    def _levels(self, value, name: str, signed: bool = False) -> np.ndarray:
        if value is None:
            return np.zeros(self.n_dof)
        arr = np.broadcast_to(np.asarray(value, dtype=float), (self.n_dof,)).copy()
        if not np.all(np.isfinite(arr)) or (not signed and np.any(arr < 0)):
            raise ValueError(f"{name} must be {'finite' if signed else 'finite and >= 0'} with {self.n_dof} entries, got {value!r}")
        return arr

    def _set(self, drive: np.ndarray) -> None:
        n, T = self.n_dof, self.transmission.T
        self._drive = drive
        self.rotor_inertia, self.viscous, self.coulomb, self.offset = (drive[k * n:(k + 1) * n] for k in range(4))
        self._T = T
        self._A = T.T @ (self.rotor_inertia[:, None] * T)
        self._point = None

    # -- parameters -----------------------------------------------------------------
    @property
    def drive_names(self) -> tuple[str, ...]:
        """``motorK.rotor_inertia``, ``motorK.viscous``, ``motorK.coulomb`` (K = 1..n), then ``JOINT.offset``."""
        joints = self.nominal.joint_names or tuple(f"joint{k}" for k in range(1, self.n_dof + 1))
        return _drive_names(self.n_dof) + tuple(f"{j}.offset" for j in joints)

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(self.nominal.param_names) + self.drive_names

    @property
    def theta(self) -> np.ndarray:
        return np.concatenate([np.asarray(self.nominal.theta, dtype=float), self._drive])

    @property
    def has_regressor(self) -> bool:
        return self.nominal.has_regressor

    @property
    def unknown(self) -> tuple[str, ...]:
        return ()

    @property
    def nonnegative(self) -> tuple[str, ...]:
        return tuple(self.nominal.nonnegative) + _drive_names(self.n_dof)

    @property
    def parameter_groups(self) -> dict[str, tuple[str, ...]]:
        """The nominal model's groups, with the drive parameters in ``all`` and ``base`` and as ``drive``."""
        groups = dict(getattr(self.nominal, "parameter_groups", {"all": self.nominal.param_names, "base": ()}))
        groups.update(all=self.param_names, base=tuple(groups.get("base", ())) + self.drive_names, drive=self.drive_names)
        return groups

    def with_theta(self, theta) -> "TransmissionArm":
        """The same arm with parameters ``theta`` (shape ``(p,)``, :attr:`param_names` order)."""
        theta = np.asarray(theta, dtype=float)
        p0 = len(self.nominal.param_names)
        if theta.shape != (len(self.param_names),):
            raise ValueError(f"theta must have {len(self.param_names)} entries, got shape {theta.shape}")
        new = object.__new__(TransmissionArm)
        new.__dict__.update(self.__dict__)
        new.nominal = self.nominal.with_theta(theta[:p0]) if p0 else self.nominal
        new._set(theta[p0:].copy())
        return new

    def recipe(self) -> dict:
        return self.nominal.recipe()

    # -- the drive's torque ---------------------------------------------------------
    def _motor_terms(self, v):
        w = np.asarray(v, dtype=float) @ self._T.T
        th = np.tanh(w / self.coulomb_velocity)
        return w, th

    def drive_friction(self, v) -> np.ndarray:
        r""":math:`T^T[f_v\circ w + f_c\circ\tanh(w/v_s)] + \tau_0` (N·m), shape ``(..., n)``."""
        w, th = self._motor_terms(v)
        return (self.viscous * w + self.coulomb * th) @ self._T + self.offset

    def drive_friction_jacobian(self, v) -> np.ndarray:
        r""":math:`S(\dot q) = T^T\mathrm{diag}(f_v + f_c(1 - \tanh^2(w/v_s))/v_s)T`, shape ``(..., n, n)``."""
        _, th = self._motor_terms(v)
        s = self.viscous + self.coulomb / self.coulomb_velocity * (1.0 - th**2)
        return np.einsum("ki,...k,kj->...ij", self._T, s, self._T)

    # -- dynamics -------------------------------------------------------------------
    def H(self, q):
        r""":math:`H_{links}(q) + T^T\mathrm{diag}(I_a)T`."""
        return self.nominal.H(q) + self._A

    C = _links_function("C", "The links' Coriolis matrix (the rotor term is constant and adds none).")
    g = _links_function("g", "The links' gravity torque.")

    @property
    def F(self) -> np.ndarray:
        """The viscous part: the links' :math:`F` plus :math:`T^T\\mathrm{diag}(f_v)T` (not diagonal for a coupled motor)."""
        return np.asarray(self.nominal.F, dtype=float) + self._T.T @ (self.viscous[:, None] * self._T)

    tau_max = _links("tau_max")
    q_reference = _links("q_reference")
    q_min = _links("q_min")
    q_max = _links("q_max")
    joint_names = _links("joint_names")

    def bias(self, q, v):
        return self.nominal.bias(q, v) + self.drive_friction(v)

    def fdyn(self, q, v, tau):
        return self.fdyn_damped(q, v, tau, np.zeros(self.n_dof))

    def fdyn_damped(self, q, v, tau, e):
        e = np.asarray(e, dtype=float)
        H = self.H(q) + e[..., :, None] * np.eye(self.n_dof)
        rhs = np.asarray(tau, dtype=float) - self.bias(q, v)
        return np.linalg.solve(H, rhs[..., None])[..., 0]

    def inverse_dynamics(self, q, v, a):
        return self.nominal.inverse_dynamics(q, v, a) + np.asarray(a, dtype=float) @ self._A + self.drive_friction(v)

    @property
    def friction_is_linear(self) -> bool:
        return self.nominal.friction_is_linear and not np.any(self.coulomb)

    def friction_slope(self, v) -> np.ndarray:
        """The links' slope plus the row sums of :math:`|S|`, a diagonal that bounds :math:`S` (module docstring)."""
        v = np.asarray(v, dtype=float)
        return self.nominal.friction_slope(v) + np.sum(np.abs(self.drive_friction_jacobian(v)), axis=-1)

    @property
    def damping_rate(self) -> float:
        r"""Spectral radius of :math:`H^{-1}(q_{ref})[\mathrm{diag}(S_{links}) + S(0)]` (1/s)."""
        zero = np.zeros(self.n_dof)
        S = np.diag(self.nominal.friction_slope(zero)) + self.drive_friction_jacobian(zero)
        return float(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(self.H(self.q_reference), S)))))

    # -- derivatives (the extended Kalman filter) -----------------------------------
    def _links_id_derivatives(self, q, v, a):
        r""":math:`\partial\,\mathrm{ID}_{links}/\partial q` and :math:`/\partial\dot q` at one sample (the links' own friction included)."""
        pin_model = getattr(self.nominal, "pinocchio_model", None)
        if pin_model is not None:
            import pinocchio as pin

            if self._point is None:
                self._point = pin_model.createData()
            dq, dv, _ = pin.computeRNEADerivatives(pin_model, self._point, q, v, a)
            return np.array(dq), np.array(dv) + np.diag(self.nominal.friction_slope(v))
        # any other model: its forward-dynamics Jacobians at the torque that gives ``a`` are -H^-1 dID
        Hn = self.nominal.H(q)
        dq, dv, _ = self.nominal.fdyn_derivatives(q, v, self.nominal.inverse_dynamics(q, v, a))
        return -Hn @ dq, -Hn @ dv

    def fdyn_damped_derivatives_point(self, q, v, tau, e):
        r"""One sample: ``(a, dq, dv, dtau)`` of :math:`\tilde a = (H + E)^{-1}[\tau - \text{bias}]`, ``E`` held.

        :math:`\partial\tilde a/\partial q = -(H + E)^{-1}\partial\mathrm{ID}_{links}/\partial q`,
        :math:`\partial\tilde a/\partial\dot q = -(H + E)^{-1}[\partial\mathrm{ID}_{links}/\partial\dot q + S]`,
        :math:`\partial\tilde a/\partial\tau = (H + E)^{-1}` (the rotor term is constant).
        """
        q, v, tau, e = (np.asarray(x, dtype=float) for x in (q, v, tau, e))
        Hd = self.H(q) + np.diag(e)
        Hinv = np.linalg.inv(Hd)
        a = Hinv @ (tau - self.bias(q, v))
        dq, dv = self._links_id_derivatives(q, v, a)
        return a, -Hinv @ dq, -Hinv @ (dv + self.drive_friction_jacobian(v)), Hinv

    def fdyn_damped_derivatives(self, q, v, tau, e):
        """Jacobians of :meth:`fdyn_damped`, batched over leading axes (:meth:`fdyn_damped_derivatives_point` per sample)."""
        arrays = [np.asarray(x, dtype=float) for x in (q, v, tau, e)]
        shape = np.broadcast_shapes(*(x.shape[:-1] for x in arrays))
        rows = [np.broadcast_to(x, shape + (self.n_dof,)).reshape(-1, self.n_dof) for x in arrays]
        out = [self.fdyn_damped_derivatives_point(*r)[1:] for r in zip(*rows)]
        return tuple(np.stack([o[k] for o in out]).reshape(shape + (self.n_dof, self.n_dof)) for k in range(3))

    def fdyn_derivatives(self, q, v, tau):
        return self.fdyn_damped_derivatives(q, v, tau, np.zeros(self.n_dof))

    # -- regressor (Property 5) -----------------------------------------------------
    def drive_regressor(self, x, a, xi=None) -> np.ndarray:
        r"""The drive columns: :math:`T_k^T(T\ddot q)_k`, :math:`T_k^T(T\xi)_k`, :math:`T_k^T\tanh((T\xi)_k/v_s)`, then :math:`I`; ``(..., n, 4n)``."""
        xi = np.asarray(x if xi is None else xi, dtype=float)
        a = np.asarray(a, dtype=float)
        shape = np.broadcast_shapes(xi.shape, a.shape)
        w, th = self._motor_terms(np.broadcast_to(xi, shape))
        wa = np.broadcast_to(a, shape) @ self._T.T
        cols = [self._T.T * s[..., None, :] for s in (wa, w, th)]
        cols.append(np.broadcast_to(np.eye(self.n_dof), shape[:-1] + (self.n_dof, self.n_dof)))
        return np.concatenate(cols, axis=-1)

    def regressor(self, q, x, a, xi=None) -> np.ndarray:
        """The links' regressor, then :meth:`drive_regressor`, in :attr:`param_names` order."""
        Y = np.asarray(self.nominal.regressor(q, x, a, xi))
        D = self.drive_regressor(x, a, xi)
        D = np.broadcast_to(D, Y.shape[:-1] + D.shape[-1:])
        return np.concatenate([Y, D], axis=-1)

    def split_regressor(self, q, x, a, xi=None):
        """``(Y_known, Y_unknown)``: every column is known (the arm has no unknown parameters)."""
        Y = self.regressor(q, x, a, xi)
        return Y, Y[..., :0]

    def __repr__(self) -> str:
        return f"<TransmissionArm {self.name!r}, {self.n_dof} joints{', coupled' if self.transmission.coupled else ''}>"
