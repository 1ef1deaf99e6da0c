r"""Building a :class:`~rovo.models.urdf.model.UrdfModel` from a URDF file: :func:`from_urdf`."""

from __future__ import annotations

import math

import numpy as np

from rovo._util.checks import finite_array
from rovo.models.urdf.description import _describe
from rovo.models.urdf.model import UrdfModel, _import_pinocchio, pinocchio_model


#: Largest admitted damping (N·m·s/rad), armature (kg·m²) or Coulomb level (N·m) of a joint: beyond any arm's,
#: and far enough from the doubles' range that the dynamics stay finite.
PHYSICAL_LIMIT = 1e6


def _per_joint(value, name: str, n: int, default: np.ndarray, *, allow_negative=False) -> np.ndarray:
    if value is None:  # the URDF's own values, checked alike
        value, name = np.asarray(default, dtype=float).copy(), f"{name} (as the URDF gives it)"
    try:
        arr = finite_array(value, name)
    except ValueError:
        raise ValueError(f"{name} must be a finite number or {n} finite numbers (one per joint), got {value!r}") from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must have {n} entries (one per joint), got shape {arr.shape}")
    if not allow_negative and (np.any(arr < 0) or np.any(arr > PHYSICAL_LIMIT)):
        raise ValueError(f"{name} must be >= 0 and at most {PHYSICAL_LIMIT:g} on every joint (beyond any arm's), "
                         f"got {arr.tolist()}")
    return arr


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
        without moving joints or with a floating or planar joint; an
        ``<inertial>`` that is not physical (the message names the link: a
        mass that is not a number or not > 0, a non-finite inertia, one that
        is not positive semi-definite or breaks the triangle inequality), or
        a moving link without an ``<inertial>`` that leaves the mass matrix
        singular.
    ImportError
        If Pinocchio is not installed (``pip install 'rovo[urdf]'``).
    """
    _import_pinocchio()  # before reading the file: a missing extra is the first thing to report
    desc = _describe(path, locked_joints)
    model = pinocchio_model(desc, path)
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
    arm = UrdfModel(desc, model, damping=damping, coulomb=coulomb, armature=armature,
                    coulomb_velocity=float(coulomb_velocity), payload_link=payload_link, frame=frame,
                    name=name, reference=reference)
    _check_mass_matrix(arm, desc, path)
    return arm


def moving_joint_names(path) -> tuple[str, ...]:
    """The moving joints of a URDF file in the order of ``q``, before any is locked.

    The joints of :func:`from_urdf` without ``locked_joints`` (the
    ``<mimic>`` pairs, which are always locked, left out), read without
    building or checking the model's dynamics: the column order of a log
    that holds every joint of an arm loaded with some joints locked.

    Raises
    ------
    ValueError
        For a missing or invalid file, or one that Pinocchio cannot read
        (the message names ``path``).
    ImportError
        If Pinocchio is not installed.
    """
    _import_pinocchio()
    return tuple(pinocchio_model(_describe(path, None), path).names[1:])


#: H is taken as singular where its smallest eigenvalue is below this fraction of its largest.
SINGULAR_RATIO = 1e-12


def _check_mass_matrix(arm: UrdfModel, desc, path) -> None:
    """``ValueError`` naming the link if :math:`H` is singular at the reference configuration.

    A joint that moves no mass (its link has no ``<inertial>`` and carries no
    other link) makes :math:`H` singular, and every estimator or simulation
    on the arm would end in a singular solve.
    """
    eigenvalues, vectors = np.linalg.eigh(arm.H(arm.q_reference))
    if eigenvalues[0] > SINGULAR_RATIO * max(eigenvalues[-1], 1.0):
        return
    j = int(np.argmax(np.abs(vectors[:, 0])))
    joint = next(i for i in desc.joints if i.name == arm.joint_names[j])
    if joint.child in desc.massless:
        raise ValueError(
            f"path: link {joint.child!r} of {path}, moved by joint {joint.name!r}, has no <inertial> (or mass 0), "
            "so the mass matrix is singular: give the link its mass and inertia (or the joint an armature)"
        )
    raise ValueError(
        f"path: the mass matrix of {path} is singular at the reference configuration: joint {joint.name!r} moves "
        f"no inertia in some direction; check the <inertial> of link {joint.child!r} and of the links it carries"
    )
