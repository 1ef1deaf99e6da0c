"""The arm and the log of a command: ``--model``/``--urdf``/``--model-file`` with their options, and the log read for it."""

from __future__ import annotations

import sys
from pathlib import Path


from rovo.cli.common import (console, fail, in_option_terms, parse_floats, parse_names)


def warn_armature_from_log(arm, log, residual=None) -> None:
    """For a URDF arm loaded without ``--armature``: a warning where the log's torques look motor-side.

    The log decides (:func:`rovo.logs.armature.armature_evidence`): where a
    motor inertia removes a fifth or more of a joint's torque residual, the
    warning names the joints and the fitted values to give as ``--armature``;
    where the log cannot tell (too short, barely accelerating), it says so
    once with how to silence it; a link-side log gets no warning. ``residual``:
    the log's torque residual, if the caller has it already.
    """
    from rovo.logs.armature import armature_evidence

    found = armature_evidence(arm, log, residual=residual)
    names = arm.joint_names or tuple(f"q{k}" for k in range(1, arm.n_dof + 1))
    if found is None:
        sys.stderr.write("warning: no --armature, and the log cannot tell whether its torques include the motors' "
                         "inertia (too short to filter, or hardly accelerating): give --armature (kg m^2; 0 for "
                         "link-side torque) to silence this\n")
        return
    if not found.motor_side.any():
        return
    joints = ", ".join(f"{names[j]} {100 * found.share[j]:.0f} %" for j in range(arm.n_dof) if found.motor_side[j])
    values = ",".join(f"{a:.3g}" if side else "0" for a, side in zip(found.armature, found.motor_side))
    sys.stderr.write(f"warning: no --armature, but the log's torques look motor-side: a motor inertia removes part "
                     f"of the torque residual ({joints}); the URDF has none: try --armature {values} (kg m^2, "
                     "fitted to this log; 0 keeps link-side torque)\n")


def load_arm(model: str | None, urdf: Path | None, damping: str | None, armature: str | None,
             locked_joints: list[str] | None = None):
    """The arm of a command taking ``--model NAME`` or ``--urdf PATH`` (with ``--damping``, ``--armature``, ``--locked-joints``)."""
    from rovo import models

    if (model is None) == (urdf is None):
        fail("give exactly one of --model NAME and --urdf PATH")
    if urdf is None and (damping is not None or armature is not None):
        fail("--damping and --armature apply only with --urdf")
    if urdf is None and locked_joints is not None:
        fail("--locked-joints applies only with --urdf PATH")
    one_or_all = lambda values: values[0] if values is not None and len(values) == 1 else values  # noqa: E731
    try:
        if model is not None:
            return models.load(model)
        options = {"damping": one_or_all(parse_floats(damping, "--damping")),
                   "armature": one_or_all(parse_floats(armature, "--armature")), "locked_joints": locked_joints}
        return models.load_urdf(str(urdf), **{k: v for k, v in options.items() if v is not None})
    except (ValueError, ImportError) as exc:
        fail(in_option_terms(str(exc), {"locked_joints": "--locked-joints", "damping": "--damping", "armature": "--armature"}))


def read_input(path: Path, arm, topic: str | None, joints: str | None, all_joints: tuple[str, ...] | None = None):
    """A log of any kind (CSV, ROS bag) for ``arm``; ``--joints`` names the joints of a bag in the model's order.

    ``all_joints`` are the URDF's moving joints when ``--locked-joints``
    removed some from ``arm``: a CSV log may then hold the remaining joints'
    columns or all of them, in that order, and the locked joints' columns
    are dropped (a warning says if they are far from where the model locks
    them). A bag's joints are matched by name, so its locked joints are
    ignored.
    """
    from rovo.logs.bags import is_bag
    from rovo.logs.readers import read_any

    target = arm
    if joints is not None:
        target = parse_names(joints, "--joints")
        if len(target) != arm.n_dof:
            fail(f"--joints must name {arm.n_dof} joints (the model's), got {len(target)}: {joints!r}")
    if all_joints is None or is_bag(path):
        return read_any(path, target, topic=topic)
    return read_with_locked_columns(path, arm, all_joints)


#: Largest distance of a locked joint's logged position from where the model locks it (rad, or m) without a warning.
LOCKED_TOLERANCE = 1e-2


def read_with_locked_columns(path: Path, arm, all_joints: tuple[str, ...]):
    """A CSV log of ``arm`` (some of whose joints are locked) with its remaining joints' columns or all of them."""
    from rovo.logs.log import Log, LogError
    from rovo.logs.csv import read_log
    from rovo.logs.readers import log_joint_names

    count = len(log_joint_names(path))
    if count == arm.n_dof:
        return read_log(path, count)
    if count != len(all_joints):
        raise LogError(f"{path}: the log has {count} joint{'s' if count > 1 else ''} (q1..q{count}), but with "
                       f"--locked-joints the arm has {arm.n_dof} ({', '.join(arm.joint_names)}) and the URDF "
                       f"{len(all_joints)}: a log holds either, in that order")
    full = read_log(path, count)
    far = []
    for k, name in enumerate(all_joints):
        if name not in arm.joint_names:
            where = arm.locked_joints[name]
            off = float(abs(full.q[:, k] - where).max())
            if off > LOCKED_TOLERANCE:
                far.append(f"{name} (column q{k + 1}) is up to {off:.3g} away from where the model locks it, {where:.6g}")
    if far:
        sys.stderr.write(f"warning: --locked-joints: in the log, {'; '.join(far)} (rad, or m for a prismatic joint); "
                         "the model's kinematics are then not the arm's\n")
    keep = [all_joints.index(name) for name in arm.joint_names]
    return Log(full.t, full.q[:, keep], full.tau[:, keep])


def report_repair(data):
    """``--repair``: the repaired log, with one line per change printed."""
    from rovo.logs.repair import repair_log

    result = repair_log(data)
    for line in result.changes():
        console.print(f"repair: {line}", highlight=False)
    return result.log


def load_model_file(path: Path, model: str | None, urdf: Path | None, damping: str | None, armature: str | None,
                    locked_joints: list[str] | None = None):
    """The identified arm of ``--model-file`` (alone), else the arm of ``--model``/``--urdf``."""
    if path is None:
        return load_arm(model, urdf, damping, armature, locked_joints)
    if model is not None or urdf is not None or damping is not None or armature is not None or locked_joints is not None:
        fail("--model-file gives the whole arm; give no --model, --urdf, --damping, --armature or --locked-joints with it")
    from rovo.models import load_identified

    try:
        return load_identified(path)
    except (ValueError, ImportError) as exc:
        fail(str(exc))


def estimate_arm(model_file, model, urdf, damping, armature, locked: list[str] | None, payload: str | None, spec=None):
    """The arm of ``rovo estimate`` with its locked joints and payload, and the URDF's joints before locking (or ``None``)."""
    all_joints = urdf_joints(urdf, locked)
    arm = load_model_file(model_file, model, urdf, damping, armature, locked)
    return with_payload_option(arm, payload, spec), all_joints


def with_payload_option(arm, text: str | None, spec=None):
    """``arm`` with the payload of ``--payload MASS[,CX,CY,CZ]`` (:func:`rovo.models.add_payload`).

    Refused where the estimator of ``spec`` estimates model parameters
    that the payload sets (:func:`rovo.models.add_known_payload`; on
    ``puma560-2dof-payload`` the adaptive observer estimates the payload
    mass ``a9`` itself).
    """
    from rovo.models import PayloadSetsUnknown, add_known_payload, add_payload

    values = parse_floats(text, "--payload")
    if values is None:
        return arm
    if len(values) not in (1, 4):
        fail(f"--payload must be MASS or MASS,CX,CY,CZ (kg, then m), got {text!r}")
    estimated = spec is not None and spec.parameter_estimate
    try:
        return (add_known_payload if estimated else add_payload)(arm, values[0], values[1:] or None)
    except PayloadSetsUnknown as exc:
        fail(f"--payload sets {', '.join(exc.parameters)} of {arm.name!r}, which --method {spec.name} estimates itself "
             "(from 0): give no --payload with it")
    except ValueError as exc:
        fail(f"--payload: {exc}")


def urdf_joints(urdf: Path | None, locked: list[str] | None) -> tuple[str, ...] | None:
    """With ``--locked-joints``, the URDF's moving joints before locking (the columns of a log of every joint).

    Refuses a list that locks every joint.
    """
    if urdf is None or locked is None:
        return None
    from rovo.models import urdf_path
    from rovo.models.urdf import moving_joint_names

    try:
        names = moving_joint_names(urdf_path(str(urdf)))
    except (ValueError, ImportError) as exc:
        fail(str(exc))
    if set(names) <= set(locked):
        fail(f"--locked-joints locks every moving joint of {urdf} ({', '.join(names)}): leave at least one")
    return names
