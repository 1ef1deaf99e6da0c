r"""Velocity estimates written back as a ROS bag: a ``sensor_msgs/JointState`` topic whose ``velocity`` is the estimate.

The rest of a ROS stack reads joint velocities from ``JointState``
messages, so an estimate of a bag is written as one: a bag with one topic
(by default the input's topic with ``_estimated`` appended), one message per
row of the log, whose

* ``header.stamp`` and record time are the row's time as the input bag
  held it (:attr:`~rovo.logs.bags.JointStates.stamps`: the header stamp, or
  the receive time where the input's stamps were empty), in integer
  nanoseconds: :math:`s_i = s_0 + \mathrm{round}(10^9 t_i)`, which gives the
  input's stamps back exactly for any log shorter than 100 days (after
  ``--repair``, the repaired times: rows dropped as repeats are not written);
* ``name`` is the joints of the log's columns, in their order;
* ``position`` and ``effort`` are the log's :math:`q` and :math:`\tau`;
* ``velocity`` is the estimate :math:`\hat v` (rad/s).

The output's format follows its name (:func:`bag_format`): ``.bag`` is a
ROS 1 bag, ``.db3`` and ``.mcap`` a ROS 2 storage file (``sqlite3`` or
``mcap``) without its folder, which ``rosbags`` and rovo read as they are;
a name without a suffix is a ROS 2 bag folder (``metadata.yaml`` beside its
storage file) in the input's storage. Every output is atomic
(:mod:`rovo._util.atomic`): the bag is built under a temporary name and
renamed into place when complete.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from rovo._util import atomic
from rovo.logs.log import LogError

__all__ = ["BAG_OUTPUTS", "bag_format", "estimated_topic", "write_estimate_bag"]

#: Output suffix -> bag format.
BAG_OUTPUTS = {".bag": "ros1", ".db3": "sqlite3", ".mcap": "mcap"}


def bag_format(path, input_is_bag: bool) -> str | None:
    """The bag an output path names: ``"ros1"``, ``"sqlite3"``, ``"mcap"``, ``"folder"``, or ``None`` (a CSV file).

    ``.bag``, ``.db3`` and ``.mcap`` name a bag file; a folder (an existing
    one, or, when the input is a bag, a name without a suffix that is not a
    stream such as ``/dev/stdout``) a ROS 2 bag folder; anything else a CSV
    file.
    """
    path = Path(path)
    if path.suffix.lower() in BAG_OUTPUTS:
        return BAG_OUTPUTS[path.suffix.lower()]
    kind = atomic.output_kind(path)
    if kind == "directory" or (input_is_bag and not path.suffix and kind in ("absent", "link")):
        return "folder"
    return None


def estimated_topic(topic: str) -> str:
    """The default topic of the estimates of ``topic``: ``/joint_states`` -> ``/joint_states_estimated``."""
    return f"{topic.rstrip('/')}_estimated"


def _stamps(t0_ns: int, t) -> np.ndarray:
    """Integer nanoseconds :math:`s_0 + \\mathrm{round}(10^9 t_i)` of the rows (module docstring)."""
    return int(t0_ns) + np.rint(np.asarray(t, dtype=float) * 1e9).astype(np.int64)


def _messages(store, ros1: bool, stamps: np.ndarray, names, q, tau, v):
    """``(stamp, JointState)`` of every row."""
    types = store.types
    JointState, Header, Time = (types[k] for k in ("sensor_msgs/msg/JointState", "std_msgs/msg/Header",
                                                   "builtin_interfaces/msg/Time"))
    names = list(names or ())
    for i, stamp in enumerate(stamps.tolist()):
        header = {"stamp": Time(sec=stamp // 10**9, nanosec=stamp % 10**9), "frame_id": ""}
        if ros1:
            header["seq"] = i
        velocity = np.array(v[i] if v is not None else [], dtype=float)
        yield stamp, JointState(header=Header(**header), name=names, position=np.array(q[i], dtype=float),
                                velocity=velocity, effort=np.array(tau[i], dtype=float))


def _write_ros1(target: Path, topic: str, rows) -> None:
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    with Writer(target) as writer:
        conn = writer.add_connection(topic, "sensor_msgs/msg/JointState", typestore=store)
        for stamp, msg in rows(store, True):
            writer.write(conn, stamp, store.serialize_ros1(msg, conn.msgtype))


def _write_ros2(folder: Path, topic: str, rows, storage: str) -> Path:
    """A ROS 2 bag folder at ``folder`` (which must not exist); returns its storage file."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(folder, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection(topic, "sensor_msgs/msg/JointState", typestore=store)
        for stamp, msg in rows(store, False):
            writer.write(conn, stamp, store.serialize_cdr(msg, conn.msgtype))
    return next(p for p in folder.iterdir() if p.suffix in (".db3", ".mcap"))


def _scratch(path: Path):
    """A temporary folder beside ``path``, tagged as rovo's (removed by the next write if a writer is killed)."""
    return tempfile.TemporaryDirectory(prefix=f".{path.name}.{atomic.TAG}{os.getpid()}.", suffix=".tmp", dir=path.parent)


def _write(path: Path, kind: str, topic: str, rows, storage: str) -> None:
    if kind == "folder":
        with atomic.atomic_directory(path) as tmp:
            inner = tmp / path.name  # the storage file is named after its folder
            _write_ros2(inner, topic, rows, storage)
            for entry in inner.iterdir():
                os.replace(entry, tmp / entry.name)
            inner.rmdir()
        return
    with atomic.atomic_file(path) as tmp, _scratch(path) as scratch:
        if kind == "ros1":
            _write_ros1(Path(scratch) / path.name, topic, rows)
            built = Path(scratch) / path.name
        else:
            built = _write_ros2(Path(scratch) / path.stem, topic, rows, kind)
        shutil.move(built, tmp)


def write_estimate_bag(path, t, v, *, t0_ns: int, names, q, tau, topic: str, kind: str,
                       storage: str | None = None) -> None:
    """Write velocity estimates as a bag of ``sensor_msgs/JointState`` (module docstring), atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The output: a ``.bag``, ``.db3`` or ``.mcap`` file, or a ROS 2 bag folder.
    t : array_like, shape (N,)
        Row times (s) from the input's first stamp.
    v : array_like, shape (N, n), or None
        The estimate (rad/s), the messages' ``velocity`` (``None``: messages
        without one, a log as a robot records it).
    t0_ns : int
        The input's first stamp (ns since the epoch).
    names : sequence of str or None
        The joints of the columns (``None``: messages without names).
    q, tau : array_like, shape (N, n)
        The log's positions (rad) and torques (N·m), the messages' ``position`` and ``effort``.
    topic : str
        The topic to write.
    kind : str
        ``"ros1"``, ``"sqlite3"``, ``"mcap"`` or ``"folder"`` (:func:`bag_format`).
    storage : str, optional
        A folder's storage, ``"sqlite3"`` or ``"mcap"`` (default ``"mcap"``).

    Raises
    ------
    LogError
        If ``rosbags`` is missing, the shapes disagree, a value is not finite,
        or the bag cannot be written (nothing is left behind).
    """
    path = Path(path)
    q, tau = np.asarray(q, dtype=float), np.asarray(tau, dtype=float)
    v = None if v is None else np.asarray(v, dtype=float)
    if q.ndim != 2 or q.shape != tau.shape or (v is not None and v.shape != q.shape) or q.shape[0] != len(t):
        raise ValueError(f"v, q and tau must have shape ({len(t)}, n) alike, got "
                         f"{None if v is None else v.shape}, {q.shape}, {tau.shape}")
    if names is not None and len(names) != q.shape[1]:
        raise ValueError(f"names must name the {q.shape[1]} columns, got {len(names)}")
    if not all(np.all(np.isfinite(x)) for x in (q, tau) + (() if v is None else (v,))):
        raise ValueError("v, q and tau must be finite")
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise LogError(f"{path}: writing ROS bags needs rosbags: pip install 'rovo[bags]'") from None
    stamps = _stamps(t0_ns, t)

    def rows(store, ros1):
        return _messages(store, ros1, stamps, names, q, tau, v)

    try:
        _write(path, kind, topic, rows, storage or "mcap")
    except atomic.OutputError as exc:
        raise LogError(str(exc)) from None
    except OSError as exc:
        raise LogError(f"{path}: cannot write ({exc.strerror or exc})") from None
    except Exception as exc:  # rosbags' own errors
        if not type(exc).__module__.startswith("rosbags"):
            raise
        raise LogError(f"{path}: cannot write the bag ({type(exc).__name__}: {exc})") from None
