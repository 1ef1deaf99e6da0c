r"""ROS bags of ``sensor_msgs/JointState`` as rovo logs (the ``bags`` extra: ``rosbags``).

A robot running ROS records its joint states in a bag: ROS 2 bags (a
directory with ``metadata.yaml`` and its ``.db3`` or ``.mcap`` storage file,
or the storage file alone) and ROS 1 bags (one ``.bag`` file). Both are read
here with the pure-Python ``rosbags`` package into a :class:`~rovo.logs.Log`:

* **time** is the message's ``header.stamp`` (the time the state was
  sampled, not the time the recorder received it), in seconds from the first
  message's stamp: absolute ROS time (~1.7e9 s) in a double keeps only
  ~0.2 µs, too coarse to measure a logger's jitter, so the integer
  nanoseconds are differenced first. Publishers that leave the header empty
  (every stamp zero) are timed by the recorder's receive time instead; a
  few empty stamps among set ones cannot be timed and are dropped, with a
  :class:`~rovo.logs.LogWarning`;
* ``position`` is :math:`q` and ``effort`` is :math:`\tau`, row *i*'s effort
  being taken, like a CSV log's torque, as the torque applied from
  :math:`t_i` to :math:`t_{i+1}`;
* joints are matched **by name** to the names asked for (a URDF model's
  ``joint_names``), in any order and with extra joints ignored; a message
  that names none of them is another publisher's on the same topic (a
  gripper's driver beside the arm's) and is skipped; a message that holds
  some of them but lacks one is an error naming it (joints split across
  messages are not merged). Without names (the analytic models) every
  message must have exactly the model's number of joints, taken in the
  message's order.

The topic is the bag's only ``JointState`` topic unless ``topic`` names one.
Every problem raises :class:`~rovo.logs.LogError` naming the bag: a missing
or unreadable file, no or several ``JointState`` topics, a message without
effort, a missing joint or one named twice, a non-finite value, stamps that
do not strictly increase, a corrupt file (message numbers count from 1 in
the topic's order).
"""

from __future__ import annotations

import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rovo.logs.log import Log, LogError, LogWarning

__all__ = ["BAG_SUFFIXES", "JOINT_STATE", "JointStates", "bag_joint_names", "is_bag", "read_bag", "read_joint_states"]

#: The message type read (``rosbags`` names ROS 1 types the same way).
JOINT_STATE = "sensor_msgs/msg/JointState"
#: File suffixes of bags; a directory is a ROS 2 bag.
BAG_SUFFIXES = (".bag", ".db3", ".mcap")


def is_bag(path) -> bool:
    """Whether ``path`` names a bag: a ``.bag``, ``.db3`` or ``.mcap`` file, or a directory (ROS 2)."""
    path = Path(path)
    return path.suffix.lower() in BAG_SUFFIXES or path.is_dir()


def _reader(path: Path):
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise LogError(f"{path}: reading ROS bags needs rosbags: pip install 'rovo[bags]'") from None
    if not path.exists():
        raise LogError(f"{path}: file not found")
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise LogError(f"{path}: is a directory but not a ROS 2 bag (no metadata.yaml)")
    # Bags without embedded message definitions (older rosbag2 sqlite files) use the
    # standard definitions; JointState is the same in every ROS 2 distribution.
    return AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))


def _topic(path: Path, connections, topic: str | None):
    states = sorted({c.topic for c in connections if c.msgtype == JOINT_STATE})
    if topic is None:
        if len(states) != 1:
            found = f"{len(states)} ({', '.join(states)})" if states else "none"
            others = sorted({f"{c.topic} [{c.msgtype}]" for c in connections})
            hint = "; name one with topic=" if states else f"; its topics: {', '.join(others) or 'none'}"
            raise LogError(f"{path}: needs exactly one {JOINT_STATE} topic, found {found}{hint}")
        return states[0]
    if topic not in states:
        raise LogError(f"{path}: no {JOINT_STATE} topic {topic!r}; its JointState topics: {', '.join(states) or 'none'}")
    return topic


def _columns(path: Path, topic: str, k: int, names: list[str], joint_names, n_dof: int | None) -> list[int] | None:
    """Indices into a message's arrays of the wanted joints; ``None`` for a message that names none of them."""
    if joint_names is None:
        if names and len(names) != n_dof:
            raise LogError(
                f"{path}: message {k} of {topic} has {len(names)} joints ({', '.join(names)}) but the model has "
                f"{n_dof}; name the joints to use (joint names of the model, or --joints)")
        return list(range(n_dof))
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise LogError(f"{path}: message {k} of {topic} names {', '.join(repeated)} more than once "
                       f"(its joints: {', '.join(names)}): which value is the joint's cannot be told")
    index = {name: j for j, name in enumerate(names)}
    missing = [name for name in joint_names if name not in index]
    if len(missing) == len(joint_names) and names:
        return None
    if missing:
        raise LogError(f"{path}: joint {missing[0]!r} is missing from message {k} of {topic} "
                       f"(its joints: {', '.join(names) or 'none'})")
    return [index[name] for name in joint_names]


@contextmanager
def _messages(path: Path, topic: str | None):
    """``(topic, messages)``: the chosen topic and its ``(number from 1, message, receive time)``, errors as ``LogError``."""
    reader = _reader(path)
    try:
        with reader:
            chosen = _topic(path, reader.connections, topic)
            conns = [c for c in reader.connections if c.topic == chosen]
            yield chosen, ((k, reader.deserialize(raw, conn.msgtype), int(timestamp))
                           for k, (conn, timestamp, raw) in enumerate(reader.messages(connections=conns), start=1))
    except LogError:
        raise
    except MemoryError:  # a corrupt record length asks for more memory than there is
        raise LogError(f"{path}: cannot read the bag: a record asks for more memory than there is, so the file is "
                       "corrupt or truncated") from None
    except Exception as exc:  # rosbags raises its own error types for corrupt or unsupported bags
        raise LogError(f"{path}: cannot read the bag ({type(exc).__name__}: {exc})") from None


def bag_joint_names(path, *, topic: str | None = None) -> tuple[str, ...]:
    """The joint names of the first ``JointState`` message of a bag's topic (``LogError`` if it has none)."""
    path = Path(path)
    with _messages(path, topic) as (chosen, messages):
        for _, msg, _ in messages:
            if not len(msg.name):
                raise LogError(f"{path}: the JointState messages of {chosen} name no joints")
            return tuple(msg.name)
    raise LogError(f"{path}: topic {chosen} has no messages")


def read_bag(path, joint_names=None, *, n_dof: int | None = None, topic: str | None = None) -> Log:
    """Read the ``JointState`` messages of a ROS 1 or ROS 2 bag as a log (module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        A ``.bag`` file (ROS 1), a ROS 2 bag directory, or a ``.db3`` or
        ``.mcap`` storage file.
    joint_names : sequence of str, optional
        The joints to read, in the model's order; matched by name.
    n_dof : int, optional
        Without ``joint_names``: the number of joints every message must have.
    topic : str, optional
        The ``JointState`` topic (default the bag's only one).

    Returns
    -------
    Log
        ``t`` (s, from the first stamp), ``q`` (rad) and ``tau`` (N·m), one
        row per message.

    Raises
    ------
    LogError
        For the problems listed in the module docstring.
    ValueError
        If neither ``joint_names`` nor ``n_dof`` is given.
    """
    return read_joint_states(path, joint_names, n_dof=n_dof, topic=topic).log


@dataclass(frozen=True)
class JointStates:
    """What :func:`read_joint_states` read of a bag: the log and what a bag of estimates needs to match it.

    Attributes
    ----------
    log : Log
        The log, as :func:`read_bag` returns it.
    topic : str
        The ``JointState`` topic read.
    names : tuple of str or None
        The joints of the log's columns, in order: the names asked for, or
        (read by order) the first message's names; ``None`` where the
        messages name no joints.
    stamps : ndarray of int64, shape (N,)
        The time of each row as the bag holds it (ns): the header stamp, or
        the receive time where every stamp is empty; ``log.t`` is
        ``(stamps - stamps[0]) / 1e9``.
    velocity : ndarray, shape (N, n), or None
        The messages' own ``velocity`` (rad/s) of the log's joints, where every
        row has one and it is finite; else ``None``.
    ros1 : bool
        Whether the bag is a ROS 1 bag.
    storage : str or None
        A ROS 2 bag's storage (``"sqlite3"`` or ``"mcap"``).
    """

    log: Log
    topic: str
    names: tuple | None
    stamps: np.ndarray
    velocity: np.ndarray | None
    ros1: bool
    storage: str | None


def _storage(path: Path) -> tuple[bool, str | None]:
    """``(is ROS 1, ROS 2 storage)`` of a bag by its file names."""
    if path.suffix.lower() == ".bag":
        return True, None
    files = [path] if not path.is_dir() else sorted(path.iterdir())
    return False, "mcap" if any(f.suffix.lower() == ".mcap" for f in files) else "sqlite3"


def _velocity_row(msg, cols: list[int], width: int):
    """The message's ``velocity`` of the wanted joints, or ``None`` where it has none (or not one per joint)."""
    velocity = np.asarray(msg.velocity, dtype=float)
    if velocity.size != width:
        return None
    row = velocity[cols]
    return row if np.all(np.isfinite(row)) else None


def _message_rows(path: Path, chosen: str, messages, joint_names, n_dof):
    """The rows of the messages that hold the wanted joints: ``(rows, skipped names, first names)``.

    Each row is ``(stamp ns, receive time ns, q, tau, velocity or None)``.
    """
    rows, last_names, cols, skipped, first = [], None, None, {}, None
    for k, msg, timestamp in messages:
        names = list(msg.name)
        if names != last_names:
            cols, last_names = _columns(path, chosen, k, names, joint_names, n_dof), names
        if cols is None:  # another publisher's joints
            skipped.update(dict.fromkeys(names))
            continue
        position, effort = np.asarray(msg.position, dtype=float), np.asarray(msg.effort, dtype=float)
        width = len(names) if names else len(position)
        for label, arr in (("position", position), ("effort", effort)):
            if arr.size == 0:
                raise LogError(f"{path}: message {k} of {chosen} has no {label}; rovo needs joint positions "
                               "and efforts (torques)")
            if arr.size != width:
                raise LogError(f"{path}: message {k} of {chosen} has {arr.size} {label} values for {width} joints")
        if joint_names is None and position.size != n_dof:
            raise LogError(f"{path}: message {k} of {chosen} has {position.size} joints but the model has {n_dof}")
        row_q, row_tau = position[cols], effort[cols]
        if not (np.all(np.isfinite(row_q)) and np.all(np.isfinite(row_tau))):
            raise LogError(f"{path}: message {k} of {chosen}: non-finite position or effort")
        first = names if first is None else first
        stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        rows.append((stamp, timestamp, row_q, row_tau, _velocity_row(msg, cols, width)))
    return rows, skipped, first


def _timed_rows(path: Path, chosen: str, rows: list) -> tuple[list, np.ndarray]:
    """The rows that can be timed and their times (ns): a few unset stamps among set ones dropped (module docstring)."""
    unset = [k for k, row in enumerate(rows) if row[0] == 0]
    if unset and len(unset) < len(rows):  # a few messages without a stamp among stamped ones: not timed, dropped
        warnings.warn(f"{path}: {len(unset)} message{'s' if len(unset) > 1 else ''} of {chosen} (the first is message "
                      f"{unset[0] + 1} read) {'have' if len(unset) > 1 else 'has'} an empty header stamp (0) among "
                      "stamped ones; dropped, since no time can be given to them", LogWarning, stacklevel=3)
        rows = [row for row in rows if row[0] != 0]
        if len(rows) < 2:
            raise LogError(f"{path}: topic {chosen} has {len(rows)} stamped message; need at least 2")
    stamped = any(row[0] for row in rows)
    ns = np.array([row[0] if stamped else row[1] for row in rows], dtype=np.int64)
    step = np.diff(ns)
    if np.any(step <= 0):  # integer nanoseconds: a positive step is at least MIN_INTERVAL
        i = int(np.argmax(step <= 0)) + 1
        raise LogError(f"{path}: message {i + 1} of {chosen}: time does not strictly increase "
                       f"(stamp {ns[i]} ns after {ns[i - 1]} ns)")
    return rows, ns


def read_joint_states(path, joint_names=None, *, n_dof: int | None = None, topic: str | None = None) -> JointStates:
    """Read a bag as :func:`read_bag` does, with the names, stamps and velocities of its rows (:class:`JointStates`).

    Parameters and errors are those of :func:`read_bag`.
    """
    if joint_names is None and n_dof is None:
        raise ValueError("read_bag needs joint_names or n_dof")
    joint_names = None if joint_names is None else [str(j) for j in joint_names]
    path = Path(path)
    with _messages(path, topic) as (chosen, messages):
        rows, skipped, first = _message_rows(path, chosen, messages, joint_names, n_dof)
    if not rows and skipped:
        raise LogError(f"{path}: no message of {chosen} names the joints {', '.join(joint_names)} "
                       f"(its messages name: {', '.join(skipped)})")
    if len(rows) < 2:
        holding = "" if joint_names is None else f" with the joints {', '.join(joint_names)}"
        raise LogError(f"{path}: topic {chosen} has {len(rows)} message{'' if len(rows) == 1 else 's'}{holding}; "
                       "need at least 2")
    rows, ns = _timed_rows(path, chosen, rows)
    log = Log((ns - ns[0]) / 1e9, np.array([row[2] for row in rows]), np.array([row[3] for row in rows]))
    velocity = None if any(row[4] is None for row in rows) else np.array([row[4] for row in rows])
    names = tuple(joint_names) if joint_names is not None else (tuple(first) if first else None)
    return JointStates(log, chosen, names, ns, velocity, *_storage(path))
