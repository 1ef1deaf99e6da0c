"""ROS bags of JointState for the tests: a jittered two-joint run written as ROS 1 and ROS 2 (sqlite3, MCAP) bags."""

from __future__ import annotations

import rovo

from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore

from rovo.logs import Log

URDF = rovo.models.urdf_path("puma560-2dof")
JOINTS = ("shoulder", "elbow")  # the URDF's joints, in its order
EXTRA = ("gripper", "wrist_roll")
T0_NS = 1_714_000_000_123_456_789  # an absolute ROS time


def make_log(rows: int = 400, seed: int = 0):
    """A log with jittered integer-nanosecond stamps (as a bag stores them) and its stamps."""
    rng = np.random.default_rng(seed)
    ns = T0_NS + 4_000_000 * np.arange(rows) + rng.integers(-150_000, 150_000, rows)
    t = (ns - ns[0]) / 1e9
    q = np.stack([0.4 * np.sin(2 * np.pi * 0.5 * t), 1.0 + 0.3 * np.cos(2 * np.pi * 0.8 * t)], -1)
    q += np.deg2rad(0.0818) * rng.standard_normal(q.shape)
    tau = np.stack([40 + 10 * np.sin(2 * np.pi * 0.5 * t), 8 * np.cos(t)], -1) + rng.standard_normal(q.shape)
    return Log(t, q, tau), ns


def messages(typestore, log: Log, ns, seed: int = 1):
    """JointState messages of ``log`` with the model's joints and two extra ones, in a new order every message."""
    JointState = typestore.types["sensor_msgs/msg/JointState"]
    Header = typestore.types["std_msgs/msg/Header"]
    Time = typestore.types["builtin_interfaces/msg/Time"]
    rng = np.random.default_rng(seed)
    for i, stamp in enumerate(ns.tolist()):
        values = {JOINTS[0]: (log.q[i, 0], log.tau[i, 0]), JOINTS[1]: (log.q[i, 1], log.tau[i, 1]),
                  EXTRA[0]: (0.01 * i, -1.0), EXTRA[1]: (3.0, 0.5)}
        names = [str(x) for x in rng.permutation(list(values))]
        header = {"stamp": Time(sec=stamp // 10**9, nanosec=stamp % 10**9), "frame_id": ""}
        if "seq" in Header.__dataclass_fields__:  # ROS 1
            header["seq"] = i
        yield stamp + 500_000, JointState(  # received half a millisecond after it was stamped
            header=Header(**header), name=names, position=np.array([values[n][0] for n in names]),
            velocity=np.array([], dtype=float), effort=np.array([values[n][1] for n in names]))


def write_ros2(path: Path, log: Log, ns, plugin, *, topics=("/joint_states",), effort=True) -> Path:
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Writer2(path, version=9, storage_plugin=plugin) as writer:
        for topic in topics:
            conn = writer.add_connection(topic, "sensor_msgs/msg/JointState", typestore=store)
            for stamp, msg in messages(store, log, ns):
                if not effort:
                    msg.effort = np.array([], dtype=float)
                writer.write(conn, stamp, store.serialize_cdr(msg, conn.msgtype))
    return path


def write_ros1(path: Path, log: Log, ns) -> Path:
    store = get_typestore(Stores.ROS1_NOETIC)
    with Writer1(path) as writer:
        conn = writer.add_connection("/robot/joint_states", "sensor_msgs/msg/JointState", typestore=store)
        for stamp, msg in messages(store, log, ns):
            writer.write(conn, stamp, store.serialize_ros1(msg, conn.msgtype))
    return path
