"""Estimates written as a bag: each format read back by rosbags itself, stamps, names, positions and velocities as given."""

from __future__ import annotations

import numpy as np
import pytest

rosbags = pytest.importorskip("rosbags")
from support.bagfiles import JOINTS, T0_NS, make_log, write_ros2  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402
from rosbags.rosbag2 import StoragePlugin  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from rovo.logs import LogError  # noqa: E402
from rovo.logs.bag_writer import bag_format, estimated_topic, write_estimate_bag  # noqa: E402
from rovo.logs.bags import read_joint_states  # noqa: E402


def read_back(path):
    """``(topic, stamps, record times, names, position, velocity, effort)`` of every message, by rosbags alone."""
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        (conn,) = reader.connections
        rows = [(ts, reader.deserialize(raw, conn.msgtype)) for conn, ts, raw in reader.messages()]
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in rows]
    return (conn.topic, conn.msgtype, np.array(stamps), np.array([ts for ts, _ in rows]), [tuple(m.name) for _, m in rows],
            *(np.array([getattr(m, k) for _, m in rows]) for k in ("position", "velocity", "effort")))


@pytest.fixture(scope="module")
def source():
    log, ns = make_log(rows=120)
    rng = np.random.default_rng(3)
    return log, ns, rng.standard_normal(log.q.shape)


@pytest.mark.parametrize("name, kind", [("v.bag", "ros1"), ("v.db3", "sqlite3"), ("v.mcap", "mcap"), ("v", "folder")])
def test_every_format_reads_back_with_the_given_stamps_names_and_values(tmp_path, source, name, kind):
    log, ns, v = source
    out = tmp_path / name
    assert bag_format(out, True) == kind
    write_estimate_bag(out, log.t, v, t0_ns=int(ns[0]), names=JOINTS, q=log.q, tau=log.tau, topic="/est", kind=kind,
                       storage="mcap")
    topic, msgtype, stamps, received, names, position, velocity, effort = read_back(out)
    assert topic == "/est" and msgtype == "sensor_msgs/msg/JointState"
    np.testing.assert_array_equal(stamps, ns)  # the input's integer stamps, exactly
    np.testing.assert_array_equal(received, ns)
    assert set(names) == {JOINTS}
    np.testing.assert_array_equal(velocity, v)
    np.testing.assert_array_equal(position, log.q)
    np.testing.assert_array_equal(effort, log.tau)
    if kind == "folder":
        assert (out / "metadata.yaml").is_file() and (out / "v.mcap").is_file()
    else:
        assert out.is_file()
    assert [p.name for p in tmp_path.iterdir()] == [name]  # no temporary left


def test_a_bag_read_with_its_stamps_velocity_and_names(tmp_path):
    """read_joint_states gives the bag's own stamps and names, and the velocity where the messages carry one."""
    log, ns = make_log(rows=60)
    bag = write_ros2(tmp_path / "in", log, ns, StoragePlugin.MCAP)
    states = read_joint_states(bag, JOINTS)
    np.testing.assert_array_equal(states.stamps, ns)
    assert states.names == JOINTS and states.velocity is None and states.storage == "mcap" and not states.ros1
    v = np.outer(np.arange(60.0), [1.0, -2.0])
    write_estimate_bag(tmp_path / "out.db3", states.log.t, v, t0_ns=int(states.stamps[0]), names=JOINTS,
                       q=states.log.q, tau=states.log.tau, topic=estimated_topic(states.topic), kind="sqlite3")
    again = read_joint_states(tmp_path / "out.db3", JOINTS[::-1])
    assert again.topic == "/joint_states_estimated" and again.storage == "sqlite3"
    np.testing.assert_array_equal(again.velocity, v[:, ::-1])
    np.testing.assert_array_equal(again.stamps, ns)
    np.testing.assert_array_equal(again.log.q, log.q[:, ::-1])


def test_stamps_come_back_exactly_for_long_absolute_runs():
    from rovo.logs.bag_writer import _stamps

    ns = T0_NS + np.cumsum(np.random.default_rng(0).integers(1, 4_000_000_000, 20_000))  # about 11 hours
    t = (ns - ns[0]) / 1e9
    np.testing.assert_array_equal(_stamps(ns[0], t), ns)


def test_output_names_and_refusals(tmp_path, source):
    log, ns, v = source
    assert bag_format(tmp_path / "v.csv", True) is None
    assert bag_format(tmp_path / "plain", False) is None  # no suffix, CSV input: a CSV file as before
    assert bag_format("/dev/stdout", True) is None
    with pytest.raises(ValueError, match="shape"):
        write_estimate_bag(tmp_path / "x.mcap", log.t, v[:-1], t0_ns=0, names=JOINTS, q=log.q, tau=log.tau,
                           topic="/e", kind="mcap")
    with pytest.raises(ValueError, match="names"):
        write_estimate_bag(tmp_path / "x.mcap", log.t, v, t0_ns=0, names=JOINTS[:1], q=log.q, tau=log.tau,
                           topic="/e", kind="mcap")
    with pytest.raises(LogError, match="does not exist"):
        write_estimate_bag(tmp_path / "no" / "x.bag", log.t, v, t0_ns=0, names=JOINTS, q=log.q, tau=log.tau,
                           topic="/e", kind="ros1")
    assert list(tmp_path.iterdir()) == []
