"""The URDF text of an arm: reading, locking joints, attaching a payload, and the texts for Pinocchio and MuJoCo."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rovo._util.checks import number_from_text

_MOVING = ("revolute", "continuous", "prismatic")


def _floats(text, default, n=3, what: str = "a URDF attribute"):
    if text is None:
        return np.array(default, dtype=float)
    vals = np.array([number_from_text(x, what) for x in text.split()], dtype=float)
    if vals.shape != (n,):
        raise ValueError(f"{what}: expected {n} numbers, got {text!r}")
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
    def get(element, key, default):
        text = None if element is None else element.get(key)
        return default if text is None else number_from_text(text, f"joint {el.get('name')!r}: <{element.tag} {key}>")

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
    _check_numbers(root, p)
    return root


#: The URDF attributes that hold numbers, by element (``None``: any element), read strictly (:func:`number_from_text`)
#: before Pinocchio and MuJoCo parse them their own ways.
NUMERIC_ATTRIBUTES = {
    None: ("xyz", "rpy"),
    "limit": ("lower", "upper", "effort", "velocity"),
    "dynamics": ("damping", "friction"),
    "mass": ("value",),
    "inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
    "mimic": ("multiplier", "offset"),
    "safety_controller": ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"),
    "calibration": ("rising", "falling"),
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "mesh": ("scale",),
}


def _check_numbers(root: ET.Element, path: Path) -> None:
    """Every numeric attribute of the URDF is ASCII decimal or scientific notation; ``ValueError`` naming its link or joint."""
    parents = {child: parent for parent in root.iter() for child in parent}
    for el in root.iter():
        for key in NUMERIC_ATTRIBUTES[None] + NUMERIC_ATTRIBUTES.get(el.tag, ()):
            text = el.get(key)
            if text is None:
                continue
            owner = el
            while owner is not None and owner.get("name") is None:
                owner = parents.get(owner)
            named = "" if owner is None else f" {owner.tag} {owner.get('name')!r} of"
            for token in text.split():
                number_from_text(token, f"path:{named} {path}: <{el.tag} {key}>")


#: Relative tolerance of the inertia checks (of the largest principal moment): URDFs print rounded values.
INERTIA_TOLERANCE = 1e-6


def _link_mass(link, path) -> float:
    """The mass of a ``<link>`` after checking its ``<inertial>`` (0 without one); ``ValueError`` naming the link.

    A mass of 0 with a zero inertia is a massless frame (tool and end-effector
    frames of real URDFs); any other inertial must have a mass > 0, finite
    numbers, an inertia matrix that is positive semi-definite (a point mass
    has a zero one) and principal moments that satisfy the triangle
    inequality (each at most the sum of the other two), to
    :data:`INERTIA_TOLERANCE`.
    """
    where = f"path: link {link.get('name')!r} of {path}"
    el = link.find("inertial")
    if el is None:
        return 0.0
    origin = el.find("origin")
    for key in ("xyz", "rpy"):
        text = None if origin is None else origin.get(key)
        if text is not None:
            values = text.split()
            if len(values) != 3:
                raise ValueError(f"{where}: <inertial><origin {key}> must be 3 numbers, got {text!r}")
            for v in values:
                number_from_text(v, f"{where}: <inertial><origin {key}>")
    mass_el = el.find("mass")
    if mass_el is None or mass_el.get("value") is None:
        raise ValueError(f"{where}: <inertial> has no <mass value=...>")
    mass = number_from_text(mass_el.get("value"), f"{where}: <mass value>")
    inertia_el = el.find("inertia")
    if inertia_el is None:
        raise ValueError(f"{where}: <inertial> has no <inertia>")
    I = {}
    for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
        if inertia_el.get(key) is None:
            raise ValueError(f"{where}: <inertia> has no {key}")
        I[key] = number_from_text(inertia_el.get(key), f"{where}: <inertia {key}>")
    matrix = np.array([[I["ixx"], I["ixy"], I["ixz"]], [I["ixy"], I["iyy"], I["iyz"]], [I["ixz"], I["iyz"], I["izz"]]])
    if mass < 0 or (mass == 0 and np.any(matrix != 0)):
        raise ValueError(f"{where}: mass must be > 0 kg (or 0 with a zero inertia, for a massless frame), got {mass:g}")
    moments = np.linalg.eigvalsh(matrix)
    tol = INERTIA_TOLERANCE * np.abs(moments).max()
    shown = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] < -tol:
        raise ValueError(f"{where}: the inertia matrix is not positive semi-definite (principal moments {shown} kg m^2)")
    if moments[0] + moments[1] < moments[2] - tol:
        raise ValueError(
            f"{where}: the principal moments of inertia {shown} kg m^2 break the triangle inequality "
            "(each must be at most the sum of the other two)"
        )
    return mass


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
    massless: frozenset = frozenset()  # links without an <inertial>, or of mass 0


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
    massless = frozenset(el.get("name") for el in root.findall("link") if _link_mass(el, path) == 0)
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
    return _Description(str(path), root.get("name", Path(path).stem), pinocchio_xml, mujoco_xml, moving, locked, links,
                        massless)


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
