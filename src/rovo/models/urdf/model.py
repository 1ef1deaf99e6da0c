r"""The :class:`UrdfModel`: a URDF arm's dynamics through Pinocchio, batched over leading axes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rovo.models.base import ArmModel
from rovo.models.parameterisation import LinearParameterisation, Parameterised
from rovo.models.urdf.description import _Description, _describe
from rovo.models.urdf.inertia import INERTIAL_NAMES, _inertia, _transform_params
from rovo.models.urdf.kinematics import KinematicsMixin
from rovo.models.urdf.point_form import UrdfPointForm
from rovo.models.urdf.regressor import RegressorMixin


def _import_pinocchio():
    try:
        import pinocchio
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise ImportError(
            "URDF models need Pinocchio: pip install 'rovo[urdf]' (the PyPI package is 'pin')"
        ) from exc
    return pinocchio


def pinocchio_model(desc: _Description, path):
    """Pinocchio's model of the URDF text of ``desc``; ``ValueError`` naming ``path`` for an arm rovo cannot model."""
    pin = _import_pinocchio()
    if not desc.joints:
        raise ValueError(f"path: {path} has no moving (revolute, continuous or prismatic) joint")
    try:
        model = pin.buildModelFromXML(desc.pinocchio_xml)
    except (RuntimeError, ValueError) as exc:
        raise ValueError(f"path: Pinocchio cannot build a model from {path}: {exc}") from exc
    if model.nq != model.nv:
        raise ValueError(f"path: {path} has joints with more than one configuration variable")
    return model


# ----------------------------------------------------------------------------- the model


class UrdfModel(RegressorMixin, KinematicsMixin, Parameterised, ArmModel):
    """An arm described by a URDF file, with its dynamics computed by Pinocchio.

    Build it with :func:`from_urdf`. Besides the :class:`ArmModel` contract it
    has the parameterisation of Property 5 (``param_names``, ``theta``,
    ``unknown``, ``parameterisation``, ``regressor``, ``split_regressor``,
    ``with_theta``), kinematics (``jacobian``, ``jacobian_dot``,
    ``forward_kinematics``, ``frame_placement``) and the hooks of the stiff
    observer update (``friction_slope``, ``fdyn_damped``; see
    :mod:`rovo.observers.reduced_order`).

    Attributes
    ----------
    joint_names : tuple of str
        The moving joints, in the order of ``q``.
    q_min, q_max : ndarray, shape (n,)
        Position limits (rad or m; ``±inf`` for continuous joints).
    v_max : ndarray, shape (n,)
        Velocity limits (rad/s or m/s).
    q_reference : ndarray, shape (n,)
        Reference configuration: 0 where 0 is inside the limits by at least
        10 % of the range, else the middle of the range; the stiffness rule
        of the observer evaluates :math:`H` there.
    payload_link : str
        The link that carries the payload parameters.
    frame : str
        Default frame of the kinematics.
    urdf_xml : str
        The URDF text the model was built from (visual and collision
        geometry removed, locked joints fixed); :mod:`rovo.sim` loads the
        same text into MuJoCo (``mujoco_xml``).
    """

    def __init__(self, desc: _Description, pin_model, *, damping, coulomb, armature, coulomb_velocity,
                 payload_link: str, frame: str, theta=None, name=None, reference=None):
        pin = _import_pinocchio()
        self._pin = pin
        self._desc = desc
        self._base = pin_model
        self.name = name or desc.robot_name
        self.n_dof = pin_model.nv
        self.joint_names = tuple(pin_model.names[1:])
        by_name = {j.name: j for j in desc.joints}
        joints = [by_name[j] for j in self.joint_names]
        self._q_min = np.array([j.lower for j in joints])
        self._q_max = np.array([j.upper for j in joints])
        self.v_max = np.array([j.velocity for j in joints])
        self._tau_max = np.array([j.effort for j in joints])
        self.coulomb_velocity = float(coulomb_velocity)
        self.payload_link, self.frame = payload_link, frame
        if reference is None:
            span = self.q_max - self.q_min
            with np.errstate(invalid="ignore"):
                margin = np.where(np.isfinite(span), 0.1 * span, 0.0)
                inside = (self.q_min + margin <= 0) & (self.q_max - margin >= 0)
            reference = np.where(inside, 0.0, 0.5 * (np.where(inside, 0.0, self.q_min) + np.where(inside, 0.0, self.q_max)))
        self._q_reference = np.asarray(reference, dtype=float)
        fid = pin_model.getFrameId(payload_link)
        frame_obj = pin_model.frames[fid]
        self._payload_joint = frame_obj.parentJoint
        self._payload_placement = frame_obj.placement
        self.parameterisation = self._build_parameterisation(damping, coulomb, armature)
        self.theta = self.parameterisation.theta if theta is None else np.asarray(theta, dtype=float)
        self._setup_models()

    # -- construction ---------------------------------------------------------------
    def _build_parameterisation(self, damping, coulomb, armature) -> LinearParameterisation:
        n, m = self.n_dof, self._base
        names, values = [], []
        for j, joint in enumerate(self.joint_names, start=1):
            names += [f"{joint}.{p}" for p in INERTIAL_NAMES]
            values.append(m.inertias[j].toDynamicParameters())
        names += [f"{j}.damping" for j in self.joint_names] + [f"{j}.coulomb" for j in self.joint_names]
        names += [f"{j}.armature" for j in self.joint_names] + [f"payload.{p}" for p in INERTIAL_NAMES]
        theta = np.concatenate(values + [damping, coulomb, armature, np.zeros(10)])
        n_coef = 13 * n
        matrix = np.zeros((n_coef, n_coef + 10))
        matrix[:, :n_coef] = np.eye(n_coef)
        R, p = self._payload_placement.rotation, self._payload_placement.translation
        T = np.stack([_transform_params(e, R, p) for e in np.eye(10)], axis=1)
        row = 10 * (self._payload_joint - 1)
        matrix[row:row + 10, n_coef:] = T
        nonnegative = tuple(f"{j}.{p}" for j in self.joint_names for p in ("m", "damping", "coulomb", "armature"))
        return LinearParameterisation(tuple(names), theta, matrix, tuple(f"payload.{p}" for p in INERTIAL_NAMES),
                                      nonnegative=nonnegative + ("payload.m",))

    def _setup_models(self) -> None:
        pin, n = self._pin, self.n_dof
        coef = np.asarray(self.parameterisation.coefficients(self.theta))
        batch = coef.shape[:-1]
        self._batch = batch
        flat = coef.reshape(-1, coef.shape[-1])
        self._models, self._datas = [], []
        for c in flat:
            m = self._base.copy()
            for j in range(1, n + 1):
                m.inertias[j] = _inertia(pin, c[10 * (j - 1):10 * j])
            m.armature = np.array(c[12 * n:13 * n])
            self._models.append(m)
            self._datas.append(m.createData())
        self._damping = flat[:, 10 * n:11 * n].reshape(batch + (n,))
        self._coulomb = flat[:, 11 * n:12 * n].reshape(batch + (n,))
        self._armature = flat[:, 12 * n:13 * n].reshape(batch + (n,))
        # scratch arrays of the one-sample path
        self._qa, self._va, self._ta = np.zeros(n), np.zeros(n), np.zeros(n)
        self._fd = self._damping.tolist() if not batch else None
        self._fc = self._coulomb.tolist() if not batch else None
        self._has_coulomb = bool(np.any(self._coulomb != 0))
        self._has_damping = bool(np.any(self._damping != 0))
        self._damped = None  # [key, model, data] of fdyn_damped_point
        self._inertial = None  # (gravity-free model, data, zeros, q scratch) of inertia_product_point

    # -- parameters -----------------------------------------------------------------
    def with_theta(self, theta) -> "UrdfModel":
        """The same arm with parameters ``theta``, shape ``(p,)`` or batched ``(..., p)``.

        A batched ``theta`` gives a model whose functions take inputs with the
        same leading axes (one Pinocchio model per batch entry).
        """
        theta = np.asarray(theta, dtype=float)
        if theta.shape[-1:] != self.theta.shape[-1:]:
            raise ValueError(f"theta must have {self.theta.shape[-1]} entries on its last axis, got shape {theta.shape}")
        new = object.__new__(UrdfModel)
        new.__dict__.update({k: v for k, v in self.__dict__.items() if not k.startswith("_") or k in (
            "_pin", "_desc", "_base", "_q_min", "_q_max", "_q_reference", "_tau_max", "_payload_joint",
            "_payload_placement")})
        new.theta = theta
        new._setup_models()
        return new

    def with_payload(self, mass: float, com=(0.0, 0.0, 0.0), inertia=None) -> "UrdfModel":
        """The arm with a payload rigidly fixed to :attr:`payload_link`, built from a new URDF text.

        The payload becomes a link of the URDF (so a MuJoCo plant of the
        returned model carries it too); its parameters are part of the
        payload link's body, and the ``payload.*`` entries of ``theta`` stay 0.
        ``mass`` in kg, ``com`` (m) in the link's frame, ``inertia`` (kg·m²)
        about the centre of mass.
        """
        if self._batch:
            raise ValueError("with_payload needs a model with one parameter set (its theta is batched)")
        inertia = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
        source = self._desc.source
        desc = _describe(source, list(self._desc.locked), (self.payload_link, float(mass), tuple(com), inertia))
        return UrdfModel(desc, pinocchio_model(desc, source), damping=self._damping, coulomb=self._coulomb,
                         armature=self._armature, coulomb_velocity=self.coulomb_velocity,
                         payload_link=self.payload_link, frame=self.frame, name=self.name, reference=self.q_reference)

    @property
    def parameter_groups(self) -> dict[str, tuple[str, ...]]:
        """``all``; ``base``: the ten inertial parameters of every link and the viscous friction; ``payload``."""
        names = self.param_names
        payload = tuple(n for n in names if n.startswith("payload."))
        base = tuple(n for n in names if n not in payload and not n.endswith((".coulomb", ".armature")))
        return {"all": names, "base": base, "payload": payload}

    # -- descriptions ---------------------------------------------------------------
    @property
    def source(self) -> str:
        """The path of the URDF file the model was read from."""
        return self._desc.source

    def recipe(self) -> dict:
        """The URDF file's path and the options the model was loaded with (:meth:`ArmModel.recipe`)."""
        return {"urdf": str(Path(self.source).resolve()), "name": self.name, "damping": self.damping.tolist(),
                "armature": self.armature.tolist(), "coulomb": self.coulomb.tolist(),
                "coulomb_velocity": self.coulomb_velocity, "payload_link": self.payload_link, "frame": self.frame,
                "locked_joints": sorted(self.locked_joints), "reference": np.asarray(self.q_reference).tolist()}

    @property
    def urdf_xml(self) -> str:
        """URDF text given to Pinocchio (continuous joints written as unbounded revolute ones)."""
        return self._desc.pinocchio_xml

    @property
    def mujoco_xml(self) -> str:
        """URDF text for MuJoCo: the same arm, without visual and collision geometry."""
        return self._desc.mujoco_xml

    @property
    def locked_joints(self) -> dict[str, float]:
        """Joints made fixed, with the position they are locked at."""
        return dict(self._desc.locked)

    @property
    def pinocchio_model(self):
        """The Pinocchio model (of the first batch entry), with the armature set."""
        return self._models[0]

    @property
    def damping(self) -> np.ndarray:
        """Viscous friction per joint (N·m·s/rad)."""
        return self._damping.copy()

    @property
    def armature(self) -> np.ndarray:
        """Motor inertia added to the diagonal of H (kg·m²)."""
        return self._armature.copy()

    @property
    def coulomb(self) -> np.ndarray:
        """Coulomb friction level per joint (N·m), 0 where off."""
        return self._coulomb.copy()

    @property
    def tau_max(self) -> np.ndarray:
        """Effort limits of the URDF (N·m; ``inf`` where it gives none)."""
        return self._tau_max

    @property
    def F(self) -> np.ndarray:
        if self._batch:
            raise ValueError("F of a batched-parameter model is batched; use bias()")
        return np.diag(self._damping)

    # -- batching -------------------------------------------------------------------
    def _loop(self, fn, arrays, out_tail):
        """Apply ``fn(model, data, *rows)`` over the broadcast batch of ``arrays`` and of ``theta``."""
        arrays = [np.asarray(a, dtype=float) for a in arrays]
        shape = np.broadcast_shapes(self._batch, *(a.shape[:-1] for a in arrays))
        rows = [np.ascontiguousarray(np.broadcast_to(a, shape + a.shape[-1:]).reshape(-1, a.shape[-1])) for a in arrays]
        count = int(np.prod(shape, dtype=int))
        if self._batch:
            which = np.broadcast_to(np.arange(len(self._models)).reshape(self._batch), shape).ravel().tolist()
        else:
            which = [0] * count
        out = np.empty((count,) + out_tail)
        models, datas = self._models, self._datas
        for k in range(count):
            i = which[k]
            out[k] = fn(models[i], datas[i], *(r[k] for r in rows))
        return out.reshape(shape + out_tail)

    def _check(self, x, name):
        x = np.asarray(x, dtype=float)
        if x.ndim == 0 or x.shape[-1] != self.n_dof:
            raise ValueError(f"{name} must have {self.n_dof} entries on its last axis, got shape {x.shape}")
        return x

    # -- dynamics -------------------------------------------------------------------
    def H(self, q):
        pin, n = self._pin, self.n_dof

        def crba(m, d, q):
            M = pin.crba(m, d, q)
            return np.triu(M) + np.triu(M, 1).T

        return self._loop(crba, [self._check(q, "q")], (n, n))

    def C(self, q, v):
        pin, n = self._pin, self.n_dof
        return self._loop(lambda m, d, q, v: pin.computeCoriolisMatrix(m, d, q, v), [self._check(q, "q"), self._check(v, "v")], (n, n))

    def g(self, q):
        pin = self._pin
        return self._loop(lambda m, d, q: pin.computeGeneralizedGravity(m, d, q), [self._check(q, "q")], (self.n_dof,))

    def friction(self, v) -> np.ndarray:
        r"""Friction torque :math:`F v + \tau_c(v)` (N·m), shape ``(..., n)``."""
        v = np.asarray(v, dtype=float)
        out = self._damping * v
        if self._has_coulomb:
            out = out + self._coulomb * np.tanh(v / self.coulomb_velocity)
        return out

    @property
    def q_min(self) -> np.ndarray:
        """Lower joint limits from the URDF (rad; ``-inf`` for continuous joints)."""
        return self._q_min

    @property
    def q_max(self) -> np.ndarray:
        """Upper joint limits from the URDF (rad; ``+inf`` for continuous joints)."""
        return self._q_max

    @property
    def q_reference(self) -> np.ndarray:
        """Reference configuration: 0 where it is well inside the limits, else their midpoint."""
        return self._q_reference

    def friction_slope(self, v) -> np.ndarray:
        r"""Diagonal of :math:`\partial(Fv + \tau_c(v))/\partial v`: :math:`f_j + f_{c,j}(1 - \tanh^2(v_j/v_s))/v_s`."""
        v = np.asarray(v, dtype=float)
        out = np.broadcast_to(self._damping, np.broadcast_shapes(self._damping.shape, v.shape))
        if self._has_coulomb:
            out = out + self._coulomb / self.coulomb_velocity * (1.0 - np.tanh(v / self.coulomb_velocity) ** 2)
        return np.array(out)

    def bias(self, q, v):
        pin = self._pin
        q, v = self._check(q, "q"), self._check(v, "v")
        # rnea at zero acceleration: C(q, v)v + g(q) (the armature term vanishes)
        zero = np.zeros(self.n_dof)
        cg = self._loop(lambda m, d, q, v: pin.rnea(m, d, q, v, zero), [q, v], (self.n_dof,))
        return cg + self.friction(v)

    def fdyn(self, q, v, tau):
        r"""Forward dynamics (3.1) by ``pin.aba``: :math:`H^{-1}[\tau - C v - F v - \tau_c(v) - g]`.

        Batched over leading axes by a Python loop over the samples.
        """
        pin = self._pin
        q, v, tau = self._check(q, "q"), self._check(v, "v"), self._check(tau, "tau")
        rhs = tau - self.friction(v)
        return self._loop(lambda m, d, q, v, t: pin.aba(m, d, q, v, t), [q, v, rhs], (self.n_dof,))

    def fdyn_damped(self, q, v, tau, e):
        r""":math:`(H(q) + \mathrm{diag}(e))^{-1}[\tau - C(q,v)v - Fv - \tau_c(v) - g(q)]`, batched.

        The forward dynamics of the arm with ``e`` (kg·m²) added to its
        armature: the linear solve of the semi-implicit observer update.
        """
        pin = self._pin
        q, v, tau, e = (self._check(x, k) for x, k in ((q, "q"), (v, "v"), (tau, "tau"), (e, "e")))
        rhs = tau - self.friction(v)

        def aba(m, d, q, v, t, e):
            base = m.armature.copy()
            m.armature = base + e
            try:
                return pin.aba(m, d, q, v, t)
            finally:
                m.armature = base

        return self._loop(aba, [q, v, rhs, e], (self.n_dof,))

    def fdyn_point(self, q, v, tau):
        """One-sample forward dynamics: ``pin.aba`` on preallocated arrays (lists of floats in and out)."""
        if self._batch:
            return super().fdyn_point(q, v, tau)
        return self._aba_point(self._models[0], self._datas[0], q, v, tau).tolist()

    def _aba_point(self, m, d, q, v, tau) -> np.ndarray:
        """``pin.aba`` of one sample on the scratch arrays ``_qa``, ``_va``, ``_ta``, which then hold q, v and the net torque."""
        qa, va, ta = self._qa, self._va, self._ta
        qa[:] = q
        va[:] = v
        if self._has_coulomb:
            vs = self.coulomb_velocity
            ta[:] = [t - f * x - c * math.tanh(x / vs) for t, f, c, x in zip(tau, self._fd, self._fc, v)]
        elif self._has_damping:
            ta[:] = [t - f * x for t, f, x in zip(tau, self._fd, v)]
        else:
            ta[:] = tau
        return self._pin.aba(m, d, qa, va, ta)

    @property
    def unknown_point_form(self) -> UrdfPointForm | None:
        """:class:`~rovo.models.urdf.point_form.UrdfPointForm` of this arm (``None`` for a batched ``theta``)."""
        return None if self._batch else UrdfPointForm(self)

    @property
    def friction_is_linear(self) -> bool:
        """True without Coulomb friction: the friction slope is then the constant ``diag(F)``."""
        return not self._has_coulomb

    def friction_slope_point(self, v) -> list[float]:
        """:meth:`friction_slope` of one sample, as a list."""
        if not self._has_coulomb:
            return list(self._fd)
        vs = self.coulomb_velocity
        return [f + c / vs * (1.0 - math.tanh(x / vs) ** 2) for f, c, x in zip(self._fd, self._fc, v)]

    def fdyn_damped_point(self, q, v, tau, e):
        """:meth:`fdyn_damped` of one sample (lists); the model with ``e`` added to its armature is cached.

        Passing the same list object ``e`` again skips even the comparison
        (the streaming observer does so while its period is constant).
        """
        if self._batch:
            return self.fdyn_damped(np.asarray(q), np.asarray(v), np.asarray(tau), np.asarray(e)).tolist()
        m, d = self._damped_model(e)
        return self._aba_point(m, d, q, v, tau).tolist()

    def _damped_model(self, e):
        """The cached Pinocchio model (and data) with ``e`` added to the armature (``e`` compared by identity, then value)."""
        cached = self._damped
        if cached is None or (cached[0] is not e and cached[3] != list(e)):
            if cached is None:
                m = self._models[0].copy()
                cached = self._damped = [None, m, m.createData(), None]
            cached[1].armature = self._armature + np.asarray(e, dtype=float)
            cached[3] = list(e)
        cached[0] = e
        return cached[1], cached[2]

    # -- derivatives (the extended Kalman filter) -----------------------------------
    def fdyn_derivatives(self, q, v, tau):
        r"""Jacobians ``(dq, dv, dtau)`` of the forward dynamics by Pinocchio's ABA derivatives (:math:`\partial\ddot q/\partial\tau = M^{-1}`), batched."""
        return self.fdyn_damped_derivatives(q, v, tau, np.zeros(self.n_dof))

    def fdyn_damped_derivatives(self, q, v, tau, e):
        r"""Jacobians of :meth:`fdyn_damped` (``e`` held) by ``pin.computeABADerivatives`` of the arm with ``e`` added to its armature, batched.

        Pinocchio differentiates :math:`\mathrm{ABA}(q, v, \tau_{net})` with
        :math:`\tau_{net} = \tau - Fv - \tau_c(v)` (the friction is rovo's), so
        :math:`\partial\tilde a/\partial v = \partial\mathrm{ABA}/\partial v - (M + E)^{-1}\,\mathrm{diag}(S)`,
        :math:`S` the friction slope.
        """
        pin, n = self._pin, self.n_dof
        q, v, tau, e = (self._check(x, k) for x, k in ((q, "q"), (v, "v"), (tau, "tau"), (e, "e")))

        def derivatives(m, d, q, v, t, e):
            base = m.armature.copy()
            m.armature = base + e
            try:
                return np.stack(pin.computeABADerivatives(m, d, q, v, t))
            finally:
                m.armature = base

        out = self._loop(derivatives, [q, v, tau - self.friction(v), e], (3, n, n))
        dq, dv, minv = out[..., 0, :, :], out[..., 1, :, :], out[..., 2, :, :]
        return dq, dv - minv * self.friction_slope(v)[..., None, :], minv

    def fdyn_damped_derivatives_point(self, q, v, tau, e):
        """One sample by one ``pin.computeABADerivatives`` on the cached damped model (:meth:`fdyn_damped_point`).

        Returns ``(a, dq, dv, dtau)`` as views of that model's Pinocchio data:
        valid until the model's next one-sample call.
        """
        if self._batch:
            return super().fdyn_damped_derivatives_point(q, v, tau, e)
        m, d = self._damped_model(e)
        qa, va, ta = self._qa, self._va, self._ta
        qa[:] = q
        va[:] = v
        if self._has_coulomb:
            ta[:] = np.asarray(tau, dtype=float) - self.friction(va)
            slope = self.friction_slope(va)
        else:
            np.multiply(self._damping, va, out=ta)
            np.subtract(tau, ta, out=ta)
            slope = self._damping
        dq, dv, minv = self._pin.computeABADerivatives(m, d, qa, va, ta)
        dv -= minv * slope
        return d.ddq, dq, dv, minv

    def inertia_product(self, q, a):
        """:math:`H(q)a` by ``pin.crba`` (with the armature), batched."""
        pin = self._pin

        def product(m, d, q, a):
            M = pin.crba(m, d, q)
            return (np.triu(M) + np.triu(M, 1).T) @ a

        return self._loop(product, [self._check(q, "q"), self._check(a, "a")], (self.n_dof,))

    def inertia_product_point(self, q, a):
        """:math:`H(q)a` of one sample: ``pin.rnea`` at zero velocity on a cached copy of the model without gravity."""
        if self._batch:
            return super().inertia_product_point(q, a)
        if self._inertial is None:
            m = self._models[0].copy()
            m.gravity.setZero()
            self._inertial = (m, m.createData(), np.zeros(self.n_dof), np.zeros(self.n_dof))
        m, d, zero, qa = self._inertial
        qa[:] = q
        return self._pin.rnea(m, d, qa, zero, np.asarray(a, dtype=float)).tolist()

    def inverse_dynamics(self, q, v, a):
        """Torque for acceleration ``a``: ``pin.rnea`` (with the armature) plus friction."""
        pin = self._pin
        q, v, a = self._check(q, "q"), self._check(v, "v"), self._check(a, "a")
        tau = self._loop(lambda m, d, q, v, a: pin.rnea(m, d, q, v, a), [q, v, a], (self.n_dof,))
        return tau + self.friction(v)

    @property
    def damping_rate(self) -> float:
        r"""Spectral radius of :math:`H^{-1}(q_{ref})\,\partial(Fv + \tau_c)/\partial v|_{v=0}` (1/s).

        The fastest rate of the friction's velocity-linear part; the observer
        needs its stiff update when this times Δ is large
        (:func:`rovo.observers.reduced_order.stiffness`).
        """
        if self._batch:
            raise ValueError("damping_rate of a batched-parameter model is batched")
        H = self.H(self.q_reference)
        S = np.diag(self.friction_slope(np.zeros(self.n_dof)))
        return float(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(H, S)))))
