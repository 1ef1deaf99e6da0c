r"""Any serial arm from its URDF file, through Pinocchio (the ``urdf`` extra: ``pin``).

:func:`from_urdf` reads a URDF description and returns a :class:`UrdfModel`
that satisfies the same contract as the analytic models of
:mod:`rovo.models` (:class:`~rovo.models.base.ArmModel`): the rigid-body
dynamics (2.8)

.. math::

    H(q)\ddot q + C(q, \dot q)\dot q + F\dot q + \tau_c(\dot q) + g(q) = \tau ,

with

* :math:`H(q)` from the composite-rigid-body algorithm (``pin.crba``) plus the
  motor inertia (``armature``, kg·m²) on its diagonal,
  :math:`H = H_{rb} + \mathrm{diag}(I_m)`;
* :math:`C(q, v)` from ``pin.computeCoriolisMatrix``. On a kinematic tree of
  one-degree-of-freedom joints this is the Christoffel-form matrix (the tests
  check Property 3, :math:`C(q,x)\xi = C(q,\xi)x`, and Property 4 on every
  arm they load, and equality with the analytic PUMA model to 1e-9);
* :math:`g(q)` from ``pin.computeGeneralizedGravity`` (gravity 9.81 m/s²
  along :math:`-z` of the URDF's root frame);
* viscous friction :math:`F = \mathrm{diag}(f_j)` (N·m·s/rad or N·s/m), from
  the URDF's ``<dynamics damping="...">`` or the ``damping`` argument;
* optional Coulomb friction, smoothed so that the dynamics stay differentiable,

  .. math::

      \tau_{c,j}(\dot q_j) = f_{c,j}\tanh(\dot q_j / v_s),

  with :math:`f_{c,j}` from ``<dynamics friction="...">`` (N·m) and the
  smoothing velocity :math:`v_s` (``coulomb_velocity``, rad/s). Below
  :math:`v_s` the friction is a steep viscous term of slope
  :math:`f_{c,j}/v_s`, which is what makes a friction model stiff; off by
  default.

Forward dynamics (the observer's :math:`\psi` of (3.2b)) is Pinocchio's
articulated-body algorithm ``pin.aba`` on the torque less the friction. The
batched functions accept leading batch axes like the analytic models, but loop
over the batch in Python (one Pinocchio call per sample): use them for
studies of a few runs, not for thousand-seed batches.

**Parameters (Property 5).** Pinocchio's joint-torque regressor
(``pin.computeJointTorqueRegressor``) is linear in ten inertial parameters per
link, :math:`\pi_j = [m, mc_x, mc_y, mc_z, I_{xx}, I_{xy}, I_{yy}, I_{xz},
I_{yz}, I_{zz}]` (kg, kg·m, kg·m², the rotational inertia about the origin of
the joint's frame). The model's parameter vector is

.. math::

    \theta = [\pi_1, \dots, \pi_n,\ f_1..f_n,\ f_{c,1}..f_{c,n},\ I_{m,1}..I_{m,n},\ \pi_p],

where :math:`\pi_p` are the ten parameters of a **payload** rigidly attached to
``payload_link`` (expressed in that link's frame, about its origin; nominal
value zero). They are the ``unknown`` parameters an adaptive law estimates,
so ``rovo.AdaptiveObserver`` and the adaptive tracking law work on any URDF
arm with an unknown payload. The regressor of the 2.14b form with
:math:`x \ne \xi` uses the symmetry of the Christoffel form,
:math:`C(q,x)\xi = \tfrac14[c(x+\xi) - c(x-\xi)]`, :math:`c(v) = C(q,v)v`.

**Joints.** Revolute and prismatic joints are the model's degrees of freedom,
in the URDF's tree order (Pinocchio's). Continuous joints are revolute joints
without position limits. Fixed joints are merged into their parent body.
Joints listed in ``locked_joints`` and every joint of a ``<mimic>`` pair
(e.g. a gripper's fingers) are made fixed at a locked position (0 if within
the joint's limits, else the middle of its range). Floating and planar joints
are rejected. Position, velocity and effort limits are read into
:attr:`UrdfModel.q_min`, :attr:`~UrdfModel.q_max`, :attr:`~UrdfModel.v_max`
and :attr:`~UrdfModel.tau_max`; the dynamics do not enforce them (the MuJoCo
plant of :mod:`rovo.plants` does).

**Kinematics.** :meth:`UrdfModel.jacobian` and :meth:`UrdfModel.jacobian_dot`
at any frame of the model (a URDF link or joint name), the six rows being the
linear then the angular velocity of the frame in axes parallel to the root
frame (Pinocchio's ``LOCAL_WORLD_ALIGNED``), so that
:math:`\dot p = J_{1:3}\dot q`, :math:`\ddot p = J_{1:3}\ddot q + \dot
J_{1:3}\dot q`.

>>> import rovo                                                        # doctest: +SKIP
>>> arm = rovo.models.from_urdf(rovo.models.urdf.example_robot("ur5"))  # doctest: +SKIP
>>> obs = rovo.ReducedOrderObserver(arm, K=10.0, dt=0.002)              # doctest: +SKIP
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .base import ArmModel
from .parameterisation import LinearParameterisation, Parameterised

__all__ = [
    "INERTIAL_NAMES",
    "UrdfModel",
    "example_robot",
    "example_robot_data_dir",
    "from_urdf",
    "payload_parameters",
]

#: Names of Pinocchio's ten inertial parameters of a body, in its order.
INERTIAL_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")

#: Serial arms of the ``example-robot-data`` package, by short name.
EXAMPLE_ROBOTS = {
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "xarm7": "xarm_description/urdf/xarm7.urdf",
    "z1": "z1_description/urdf/z1.urdf",
    "so101": "so_arm_description/urdf/so101.urdf",
    "talos-left-arm": "talos_data/robots/talos_left_arm.urdf",
    "double-pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
}

_MOVING = ("revolute", "continuous", "prismatic")


def _import_pinocchio():
    try:
        import pinocchio
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise ImportError(
            "URDF models need Pinocchio: pip install 'rovo[urdf]' (the PyPI package is 'pin')"
        ) from exc
    return pinocchio


def example_robot_data_dir() -> Path:
    """Folder ``robots/`` of the installed ``example-robot-data`` package.

    Raises
    ------
    ImportError
        If the package is not installed (``pip install example-robot-data``).
    """
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError as exc:
        raise ImportError("example-robot-data is not installed: pip install 'rovo[urdf]'") from exc
    for f in dist.files or ():
        parts = Path(f).parts
        if "robots" in parts and parts[-1].endswith(".urdf"):
            root = Path(dist.locate_file(f))
            while root.name != "robots":
                root = root.parent
            return root
    raise ImportError("example-robot-data is installed but ships no robots/ folder")


def example_robot(name: str) -> Path:
    """Path of a serial arm's URDF in ``example-robot-data``, by short name.

    ``name`` is one of :data:`EXAMPLE_ROBOTS` (``"ur5"``, ``"panda"``, ...) or
    a path relative to the package's ``robots/`` folder.
    """
    rel = EXAMPLE_ROBOTS.get(name, name)
    path = example_robot_data_dir() / rel
    if not path.is_file():
        raise ValueError(f"name must be one of {sorted(EXAMPLE_ROBOTS)} or a URDF under {example_robot_data_dir()}, got {name!r}")
    return path


# ----------------------------------------------------------------------------- URDF text


def _floats(text, default, n=3):
    if text is None:
        return np.array(default, dtype=float)
    vals = np.array([float(x) for x in text.split()], dtype=float)
    if vals.shape != (n,):
        raise ValueError(f"expected {n} numbers, got {text!r}")
    return vals


def _rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def _matrix_rpy(R) -> tuple[float, float, float]:
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if abs(math.cos(pitch)) < 1e-12:  # gimbal lock: put all of the yaw in roll
        return math.atan2(-R[1, 2], R[1, 1]), pitch, 0.0
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def _axis_rotation(axis, angle) -> np.ndarray:
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


@dataclass(frozen=True)
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    lower: float
    upper: float
    velocity: float
    effort: float
    damping: float
    friction: float
    mimic: str | None


def _joint_info(el) -> _Joint:
    limit, dyn, mimic = el.find("limit"), el.find("dynamics"), el.find("mimic")
    jtype = el.get("type", "")
    get = lambda e, k, d: float(e.get(k, d)) if e is not None and e.get(k) is not None else d  # noqa: E731
    lower, upper = get(limit, "lower", 0.0), get(limit, "upper", 0.0)
    if jtype == "continuous" or (jtype in ("revolute", "prismatic") and lower >= upper):
        lower, upper = -math.inf, math.inf
    effort = get(limit, "effort", math.inf)
    velocity = get(limit, "velocity", math.inf)
    return _Joint(
        el.get("name"), jtype, el.find("parent").get("link"), el.find("child").get("link"), lower, upper,
        velocity if velocity > 0 else math.inf, effort if effort > 0 else math.inf,
        get(dyn, "damping", 0.0), get(dyn, "friction", 0.0), None if mimic is None else mimic.get("joint"),
    )


def _lock_joint(el, info: _Joint) -> float:
    """Turn joint element ``el`` into a fixed joint at its locked position; return that position."""
    value = 0.0 if info.lower <= 0.0 <= info.upper else 0.5 * (info.lower + info.upper)
    origin = el.find("origin")
    xyz = _floats(None if origin is None else origin.get("xyz"), (0, 0, 0))
    rpy = _floats(None if origin is None else origin.get("rpy"), (0, 0, 0))
    axis_el = el.find("axis")
    axis = _floats(None if axis_el is None else axis_el.get("xyz"), (1, 0, 0))
    R = _rpy_matrix(rpy)
    if info.type == "prismatic":
        xyz = xyz + R @ (axis / np.linalg.norm(axis) * value)
    elif value != 0.0:
        R = R @ _axis_rotation(axis, value)
    for tag in ("axis", "limit", "dynamics", "mimic", "safety_controller", "calibration"):
        for child in el.findall(tag):
            el.remove(child)
    if origin is None:
        origin = ET.SubElement(el, "origin")
    origin.set("xyz", " ".join(repr(float(x)) for x in xyz))
    origin.set("rpy", " ".join(repr(float(x)) for x in _matrix_rpy(R)))
    el.set("type", "fixed")
    return value


def _read_urdf(path) -> ET.Element:
    try:
        p = Path(path)
    except TypeError as exc:
        raise ValueError(f"path must be a file path, got {path!r}") from exc
    if not p.is_file():
        raise ValueError(f"path: no URDF file at {str(p)!r}")
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"path: {p} is not valid XML ({exc})") from exc
    if root.tag != "robot":
        raise ValueError(f"path: {p} is not a URDF file (root element <{root.tag}>, expected <robot>)")
    return root


@dataclass(frozen=True)
class _Description:
    """The arm as read from its URDF: the texts handed to Pinocchio and MuJoCo, and per-joint data."""

    source: str
    robot_name: str
    pinocchio_xml: str
    mujoco_xml: str
    joints: tuple[_Joint, ...]  # the moving joints, by name lookup
    locked: dict
    links: tuple[str, ...]


def _describe(path, locked_joints, payload: tuple | None = None) -> _Description:
    root = _read_urdf(path)
    infos = {}
    for el in root.findall("joint"):
        if el.get("name") is None or el.find("parent") is None or el.find("child") is None:
            raise ValueError(f"path: {path} has a <joint> without name, parent or child")
        info = _joint_info(el)
        if info.type in ("floating", "planar"):
            raise ValueError(
                f"path: joint {info.name!r} of {path} is {info.type}: rovo models fixed-base arms of "
                "revolute, continuous and prismatic joints"
            )
        infos[info.name] = info
    links = tuple(el.get("name") for el in root.findall("link"))
    lock = set()
    for info in infos.values():
        if info.mimic is not None:
            lock |= {info.name, info.mimic}
    requested = [] if locked_joints is None else list(locked_joints)
    unknown = [j for j in requested if j not in infos or infos[j].type not in _MOVING]
    if unknown:
        moving = [n for n, i in infos.items() if i.type in _MOVING]
        raise ValueError(f"locked_joints: {unknown} are not moving joints of the URDF (its moving joints: {moving})")
    lock |= set(requested)
    locked = {}
    for el in root.findall("joint"):
        name = el.get("name")
        if name in lock and infos[name].type in _MOVING:
            locked[name] = _lock_joint(el, infos[name])
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for child in link.findall(tag):
                link.remove(child)
    for tag in ("transmission", "gazebo", "mujoco"):
        for child in root.findall(tag):
            root.remove(child)
    if payload is not None:
        _attach_payload(root, *payload)
    mujoco_xml = ET.tostring(root, encoding="unicode")
    for el in root.findall("joint"):  # Pinocchio: continuous -> revolute, so that nq == nv
        if el.get("type") == "continuous":
            el.set("type", "revolute")
            limit = el.find("limit")
            if limit is None:
                limit = ET.SubElement(el, "limit", effort="0", velocity="0")
            limit.set("lower", "-1e10")
            limit.set("upper", "1e10")
    pinocchio_xml = ET.tostring(root, encoding="unicode")
    moving = tuple(i for n, i in infos.items() if i.type in _MOVING and n not in locked)
    return _Description(str(path), root.get("name", Path(path).stem), pinocchio_xml, mujoco_xml, moving, locked, links)


def _attach_payload(root, link: str, mass: float, com, inertia) -> None:
    """Add a fixed link ``rovo_payload`` with the given inertia to ``link`` (URDF conventions)."""
    el = ET.SubElement(root, "link", name="rovo_payload")
    inertial = ET.SubElement(el, "inertial")
    ET.SubElement(inertial, "origin", xyz=" ".join(repr(float(x)) for x in com), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=repr(float(mass)))
    I = np.asarray(inertia, dtype=float)
    f = lambda x: repr(float(x))  # noqa: E731
    ET.SubElement(inertial, "inertia", ixx=f(I[0, 0]), ixy=f(I[0, 1]), ixz=f(I[0, 2]),
                  iyy=f(I[1, 1]), iyz=f(I[1, 2]), izz=f(I[2, 2]))
    joint = ET.SubElement(root, "joint", name="rovo_payload_joint", type="fixed")
    ET.SubElement(joint, "parent", link=link)
    ET.SubElement(joint, "child", link="rovo_payload")
    ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")


# ----------------------------------------------------------------------------- parameters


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


def _per_joint(value, name: str, n: int, default: np.ndarray, *, allow_negative=False) -> np.ndarray:
    if value is None:
        return np.asarray(default, dtype=float).copy()
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number or {n} numbers (one per joint), got {value!r}") from exc
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must have {n} entries (one per joint), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or (not allow_negative and np.any(arr < 0)):
        raise ValueError(f"{name} must be finite and >= 0 on every joint, got {arr.tolist()}")
    return arr


# ----------------------------------------------------------------------------- the model


class UrdfModel(Parameterised, ArmModel):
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
        geometry removed, locked joints fixed); :mod:`rovo.plants` loads the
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
        self.q_min = np.array([j.lower for j in joints])
        self.q_max = np.array([j.upper for j in joints])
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
        self.q_reference = np.asarray(reference, dtype=float)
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
        return LinearParameterisation(tuple(names), theta, matrix, tuple(f"payload.{p}" for p in INERTIAL_NAMES))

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
            "_pin", "_desc", "_base", "_tau_max", "_payload_joint", "_payload_placement")})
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
        inertia = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
        return from_urdf(
            self._desc.source, damping=self._damping, armature=self._armature, payload_link=self.payload_link,
            frame=self.frame, coulomb=self._coulomb if self._has_coulomb else False,
            coulomb_velocity=self.coulomb_velocity, locked_joints=list(self._desc.locked), name=self.name,
            reference=self.q_reference, _payload=(self.payload_link, float(mass), tuple(com), inertia),
        )

    # -- descriptions ---------------------------------------------------------------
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
        return self._aba_point(self._models[0], self._datas[0], q, v, tau)

    def _aba_point(self, m, d, q, v, tau):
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
        return self._pin.aba(m, d, qa, va, ta).tolist()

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
        cached = self._damped
        if cached is None or (cached[0] is not e and cached[3] != list(e)):
            if cached is None:
                m = self._models[0].copy()
                cached = self._damped = [None, m, m.createData(), None]
            cached[1].armature = self._armature + np.asarray(e, dtype=float)
            cached[3] = list(e)
        cached[0] = e
        return self._aba_point(cached[1], cached[2], q, v, tau)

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

    # -- regressor (Property 5) -----------------------------------------------------
    def coefficient_regressor(self, q, x, a, xi=None):
        r"""Regressor in the coefficients :math:`c = [\pi_1..\pi_n, f, f_c, I_m]`, shape ``(..., n, 13n)``.

        :math:`Y_c c = H a + C(q, x)\xi + F\xi + \tau_c(\xi) + g(q)`; ``xi``
        defaults to ``x`` (form 2.14a).
        """
        pin, n = self._pin, self.n_dof
        q, x, a = self._check(q, "q"), self._check(x, "x"), self._check(a, "a")
        zero = np.zeros(n)
        reg = lambda m, d, q, v, acc: pin.computeJointTorqueRegressor(m, d, q, v, acc)  # noqa: E731
        if xi is None:
            xi = x
            Y_pi = self._loop(reg, [q, x, a], (n, 10 * n))
        else:
            xi = self._check(xi, "xi")
            Y_pi = self._loop(lambda m, d, q, x, xi, acc: reg(m, d, q, zero, acc)
                              + 0.25 * (reg(m, d, q, x + xi, zero) - reg(m, d, q, x - xi, zero)),
                              [q, x, xi, a], (n, 10 * n))
        shape = Y_pi.shape[:-2]
        xi = np.broadcast_to(xi, shape + (n,))
        a = np.broadcast_to(a, shape + (n,))
        eye = np.eye(n)
        diag = lambda d: d[..., :, None] * eye  # noqa: E731
        return np.concatenate(
            [Y_pi, diag(xi), diag(np.tanh(xi / self.coulomb_velocity)), diag(a)], axis=-1
        )

    def regressor(self, q, x, a, xi=None):
        r"""Regressor (2.14) in :attr:`theta`: :math:`Y\theta = Ha + C(q,x)\xi + F\xi + \tau_c(\xi) + g`.

        Shape ``(..., n, p)`` with ``p = 13 n + 10``; ``xi`` defaults to ``x``.
        """
        return self.coefficient_regressor(q, x, a, xi) @ self.parameterisation.matrix

    def split_regressor(self, q, x, a, xi=None):
        """The regressor split into known and unknown (payload) columns, ``(Y_k, Y_u)``."""
        Y = self.regressor(q, x, a, xi)
        p = self.parameterisation
        return Y[..., p.known_index], Y[..., p.unknown_index]

    # -- kinematics -----------------------------------------------------------------
    def _frame_id(self, frame):
        frame = self.frame if frame is None else frame
        m = self._models[0]
        if not isinstance(frame, str) or not m.existFrame(frame):
            names = [f.name for f in m.frames][1:]
            raise ValueError(f"frame must be a frame of the model (a URDF link or joint), got {frame!r}; frames: {names}")
        return m.getFrameId(frame)

    def frame_placement(self, q, frame=None) -> np.ndarray:
        """Homogeneous transform of ``frame`` in the root frame, shape ``(..., 4, 4)``."""
        pin, fid = self._pin, self._frame_id(frame)

        def placement(m, d, q):
            pin.framesForwardKinematics(m, d, q)
            return d.oMf[fid].homogeneous

        return self._loop(placement, [self._check(q, "q")], (4, 4))

    def forward_kinematics(self, q, frame=None) -> np.ndarray:
        """Position of ``frame`` (default :attr:`frame`) in the root frame (m), shape ``(..., 3)``."""
        return self.frame_placement(q, frame)[..., :3, 3]

    def jacobian(self, q, frame=None) -> np.ndarray:
        r"""Frame Jacobian, shape ``(..., 6, n)``: rows (linear; angular) velocity in root-aligned axes."""
        pin, fid, n = self._pin, self._frame_id(frame), self.n_dof
        ref = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        return self._loop(lambda m, d, q: pin.computeFrameJacobian(m, d, q, fid, ref), [self._check(q, "q")], (6, n))

    def jacobian_dot(self, q, v, frame=None) -> np.ndarray:
        r""":math:`\dot J(q, \dot q)` of :meth:`jacobian`, shape ``(..., 6, n)``."""
        pin, fid, n = self._pin, self._frame_id(frame), self.n_dof
        ref = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

        def jdot(m, d, q, v):
            pin.computeJointJacobiansTimeVariation(m, d, q, v)
            pin.updateFramePlacements(m, d)
            return pin.getFrameJacobianTimeVariation(m, d, fid, ref)

        return self._loop(jdot, [self._check(q, "q"), self._check(v, "v")], (6, n))


def _inertia(pin, c):
    """A Pinocchio inertia from ten parameters; a massless body keeps its rotational inertia."""
    c = np.asarray(c, dtype=float)
    if abs(c[0]) < 1e-12:
        if np.any(np.abs(c[1:4]) > 1e-12):
            return pin.Inertia(0.0, np.full(3, np.nan), np.full((3, 3), np.nan))
        return pin.Inertia(0.0, np.zeros(3), _params_to_sym(c[4:]))
    return pin.Inertia.FromDynamicParameters(c)


def from_urdf(
    path,
    *,
    damping=None,
    armature=None,
    payload_link: str | None = None,
    frame: str | None = None,
    coulomb=False,
    coulomb_velocity: float = 0.05,
    locked_joints=None,
    name: str | None = None,
    reference=None,
    _payload=None,
) -> UrdfModel:
    r"""Load a serial arm from its URDF file (module docstring for the model).

    Parameters
    ----------
    path : str or Path
        The URDF file. Mesh files are not read (visual and collision
        geometry play no part in the dynamics).
    damping : float or array_like, shape (n,), optional
        Viscous friction :math:`f_j` (N·m·s/rad); default the URDF's
        ``<dynamics damping>`` (0 where absent).
    armature : float or array_like, shape (n,), optional
        Motor inertia added to :math:`H`'s diagonal (kg·m², reflected through
        the gear); default 0.
    payload_link : str, optional
        Link whose payload parameters are the model's ``unknown`` ones;
        default the child link of the last moving joint.
    frame : str, optional
        Default frame of the kinematics; default ``payload_link``.
    coulomb : bool or array_like, shape (n,)
        ``True``: Coulomb friction :math:`f_{c,j}\tanh(\dot q_j/v_s)` with
        the URDF's ``<dynamics friction>`` (N·m); an array: those levels;
        ``False`` (default): none.
    coulomb_velocity : float
        The smoothing velocity :math:`v_s` (rad/s), > 0.
    locked_joints : sequence of str, optional
        Moving joints to make fixed (besides the ``<mimic>`` pairs, which are
        always locked).
    name : str, optional
        Model name (default the URDF's robot name).
    reference : array_like, shape (n,), optional
        Reference configuration (default: 0 where it is inside the limits by
        10 % of the range, else the middle of the range).

    Raises
    ------
    ValueError
        For a missing or invalid file (names ``path``), an unknown
        ``payload_link``, ``frame`` or ``locked_joints`` entry, a ``damping``,
        ``armature`` or ``coulomb`` of the wrong length or sign, an arm
        without moving joints or with a floating or planar joint.
    ImportError
        If Pinocchio is not installed (``pip install 'rovo[urdf]'``).
    """
    pin = _import_pinocchio()
    desc = _describe(path, locked_joints, _payload)
    if not desc.joints:
        raise ValueError(f"path: {path} has no moving (revolute, continuous or prismatic) joint")
    try:
        model = pin.buildModelFromXML(desc.pinocchio_xml)
    except (RuntimeError, ValueError) as exc:
        raise ValueError(f"path: Pinocchio cannot build a model from {path}: {exc}") from exc
    if model.nq != model.nv:
        raise ValueError(f"path: {path} has joints with more than one configuration variable")
    n = model.nv
    by_name = {j.name: j for j in desc.joints}
    joints = [by_name[j] for j in model.names[1:]]
    damping = _per_joint(damping, "damping", n, [j.damping for j in joints])
    armature = _per_joint(armature, "armature", n, np.zeros(n))
    if coulomb is True:
        coulomb = np.array([j.friction for j in joints])
    elif coulomb is False or coulomb is None:
        coulomb = np.zeros(n)
    coulomb = _per_joint(coulomb, "coulomb", n, np.zeros(n))
    if not (isinstance(coulomb_velocity, (int, float)) and math.isfinite(coulomb_velocity) and coulomb_velocity > 0):
        raise ValueError(f"coulomb_velocity must be finite and > 0 (rad/s), got {coulomb_velocity!r}")
    if payload_link is None:
        payload_link = by_name[model.names[n]].child
    if payload_link not in desc.links:
        raise ValueError(f"payload_link must be a link of the URDF, got {payload_link!r}; links: {list(desc.links)}")
    fid = model.getFrameId(payload_link)
    if fid >= model.nframes or model.frames[fid].parentJoint == 0:
        raise ValueError(f"payload_link {payload_link!r} is not moved by any joint of the arm")
    frame = payload_link if frame is None else frame
    if not isinstance(frame, str) or not model.existFrame(frame):
        raise ValueError(f"frame must be a link or joint of the URDF, got {frame!r}")
    if reference is not None:
        reference = _per_joint(reference, "reference", n, np.zeros(n), allow_negative=True)
    return UrdfModel(desc, model, damping=damping, coulomb=coulomb, armature=armature,
                     coulomb_velocity=float(coulomb_velocity), payload_link=payload_link, frame=frame,
                     name=name, reference=reference)
