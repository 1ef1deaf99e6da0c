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
from pathlib import Path

import numpy as np

from rovo.logs.log import Log, LogError, LogWarning

__all__ = ["BAG_SUFFIXES", "JOINT_STATE", "bag_joint_names", "is_bag", "read_bag"]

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
    if joint_names is None and n_dof is None:
        raise ValueError("read_bag needs joint_names or n_dof")
    joint_names = None if joint_names is None else [str(j) for j in joint_names]
    path = Path(path)
    stamps, received, q, tau = [], [], [], []
    with _messages(path, topic) as (chosen, messages):
        last_names, cols, skipped = None, None, {}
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
            stamps.append(int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec))
            received.append(timestamp)
            q.append(row_q)
            tau.append(row_tau)
    if not stamps and skipped:
        raise LogError(f"{path}: no message of {chosen} names the joints {', '.join(joint_names)} "
                       f"(its messages name: {', '.join(skipped)})")
    if len(stamps) < 2:
        holding = "" if joint_names is None else f" with the joints {', '.join(joint_names)}"
        raise LogError(f"{path}: topic {chosen} has {len(stamps)} message{'' if len(stamps) == 1 else 's'}{holding}; "
                       "need at least 2")
    unset = [k for k, stamp in enumerate(stamps) if stamp == 0]
    if unset and len(unset) < len(stamps):  # a few messages without a stamp among stamped ones: not timed, dropped
        warnings.warn(f"{path}: {len(unset)} message{'s' if len(unset) > 1 else ''} of {chosen} (the first is message "
                      f"{unset[0] + 1} read) {'have' if len(unset) > 1 else 'has'} an empty header stamp (0) among "
                      "stamped ones; dropped, since no time can be given to them", LogWarning, stacklevel=2)
        keep = [k for k, stamp in enumerate(stamps) if stamp != 0]
        stamps, received, q, tau = ([x[k] for k in keep] for x in (stamps, received, q, tau))
        if len(stamps) < 2:
            raise LogError(f"{path}: topic {chosen} has {len(stamps)} stamped message; need at least 2")
    ns = np.array(received if not any(stamps) else stamps, dtype=np.int64)
    step = np.diff(ns)
    if np.any(step <= 0):  # integer nanoseconds: a positive step is at least MIN_INTERVAL
        i = int(np.argmax(step <= 0)) + 1
        raise LogError(f"{path}: message {i + 1} of {chosen}: time does not strictly increase "
                       f"(stamp {ns[i]} ns after {ns[i - 1]} ns)")
    t = (ns - ns[0]) / 1e9
    return Log(t, np.array(q), np.array(tau))
