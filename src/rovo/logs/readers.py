"""One entry point for every log a robot writes: CSV files and ROS bags.

:func:`read_any` looks at the path: a ``.bag`` file is a ROS 1 bag, a
``.db3`` or ``.mcap`` file or a directory is a ROS 2 bag (both through
:mod:`rovo.logs.bags`), anything else is a CSV log ``t,q1..qn,tau1..taun``
(:func:`rovo.logs.read_log`). The joints come from a model or a list of
names: a bag's joints are matched to them by name; a CSV log's columns are
numbered, so only their count matters.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

from rovo.models.base import ArmModel
from rovo.logs.bags import bag_joint_names, is_bag, read_bag
from rovo.logs.log import Log, LogError
from rovo.logs.csv import read_log

__all__ = ["footprint", "joint_names_of", "log_joint_names", "read_any"]


def joint_names_of(model_or_joint_names) -> tuple[tuple[str, ...] | None, int]:
    """``(joint names or None, number of joints)`` of a model or of a sequence of joint names.

    A model with ``joint_names`` (URDF models) gives its names; an analytic
    model gives ``None`` (its joints are known by their order only).

    Raises
    ------
    ValueError
        If the argument is neither a model nor a non-empty sequence of
        distinct strings.
    """
    if isinstance(model_or_joint_names, ArmModel):
        names = model_or_joint_names.joint_names
        return (None if names is None else tuple(names)), int(model_or_joint_names.n_dof)
    if isinstance(model_or_joint_names, str):
        raise ValueError(f"model_or_joint_names must be a model or a sequence of joint names, got {model_or_joint_names!r}")
    try:
        names = tuple(model_or_joint_names)
    except TypeError:
        raise ValueError(f"model_or_joint_names must be a model or a sequence of joint names, "
                         f"got {model_or_joint_names!r}") from None
    if not names or not all(isinstance(x, str) and x for x in names) or len(set(names)) != len(names):
        raise ValueError(f"joint names must be distinct non-empty strings, got {list(names)!r}")
    return names, len(names)


def read_any(path, model_or_joint_names, *, topic: str | None = None) -> Log:
    """Read a log of any supported kind (module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        A CSV log, a ROS 1 ``.bag``, a ROS 2 bag directory or its ``.db3``
        or ``.mcap`` file.
    model_or_joint_names : ArmModel or sequence of str
        The joints to read: a model (by its ``joint_names`` where it has
        them, else by order) or the joint names themselves, in the model's order.
    topic : str, optional
        A bag's ``JointState`` topic (default its only one); not for CSV.

    Returns
    -------
    Log

    Raises
    ------
    LogError
        For any problem with the file (it names the file).
    ValueError
        For a bad ``model_or_joint_names``, or a ``topic`` with a CSV log.
    """
    names, n = joint_names_of(model_or_joint_names)
    if is_bag(path):
        return read_bag(path, names, n_dof=n, topic=topic)
    if topic is not None:
        raise ValueError(f"topic applies to ROS bags only, but {path} is read as a CSV log")
    return read_log(path, n)


def footprint(path) -> list[Path]:
    """The paths a log occupies, which no output may replace or land in: the file, and for a ROS 2 bag its folder.

    A ROS 2 bag is a folder (``metadata.yaml`` and its storage files); given
    by one of its storage files (``.db3``, ``.mcap``), the folder is part of
    the log too.
    """
    path = Path(path)
    if path.suffix.lower() in (".db3", ".mcap") and (path.parent / "metadata.yaml").is_file():
        return [path, path.parent]
    return [path]


def log_joint_names(path, *, topic: str | None = None) -> tuple[str, ...]:
    """The joints a log holds: a bag's in its first ``JointState`` message, a CSV log's ``q1..qn`` columns.

    For reading a log without a model (``rovo inspect LOG``).

    Raises
    ------
    LogError
        If the file cannot be read or has no joint.
    """
    if is_bag(path):
        return bag_joint_names(path, topic=topic)
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            header = next((row for row in csv.reader(f) if any(x.strip() for x in row)), [])
    except FileNotFoundError:
        raise LogError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise LogError(f"{path}: cannot read the header ({exc})") from None
    names = [h.strip().lstrip("#").strip() for h in header]
    count = sum(1 for h in names if re.fullmatch(r"q\d+", h))
    if count == 0:
        raise LogError(f"{path}: no joint columns q1..qn in the header ({','.join(names)})")
    return tuple(f"q{k}" for k in range(1, count + 1))
