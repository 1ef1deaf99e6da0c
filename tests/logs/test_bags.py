"""Logs as robots write them: ROS 1 and ROS 2 bags of JointState read as the equivalent CSV log."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from rovo.cli import app
from rovo.logs import Log, LogError, read_velocities, write_log
from rovo.logs.readers import log_joint_names, read_any

rosbags = pytest.importorskip("rosbags")
from support.bagfiles import EXTRA, JOINTS, URDF, make_log, write_ros1, write_ros2  # noqa: E402
from rosbags.rosbag2 import StoragePlugin  # noqa: E402
from rosbags.rosbag2 import Writer as Writer2  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

runner = CliRunner()


@pytest.fixture(scope="module")
def logged(tmp_path_factory):
    """The same run as a CSV log, a ROS 2 bag in sqlite3 and in MCAP storage, and a ROS 1 bag."""
    root = tmp_path_factory.mktemp("bags")
    log, ns = make_log()
    csv = root / "run.csv"
    write_log(csv, log)
    return {
        "log": log,
        "csv": csv,
        "sqlite3": write_ros2(root / "run_sqlite3", log, ns, StoragePlugin.SQLITE3),
        "mcap": write_ros2(root / "run_mcap", log, ns, StoragePlugin.MCAP),
        "ros1": write_ros1(root / "run.bag", log, ns),
    }


BAGS = ("sqlite3", "mcap", "ros1")


@pytest.mark.parametrize("kind", BAGS)
def test_a_bag_reads_as_the_equivalent_csv(logged, kind):
    from_csv = read_any(logged["csv"], JOINTS)
    from_bag = read_any(logged[kind], JOINTS)
    for name in ("t", "q", "tau"):
        np.testing.assert_array_equal(getattr(from_bag, name), getattr(from_csv, name))
    np.testing.assert_array_equal(from_bag.q, logged["log"].q)


@pytest.mark.parametrize("kind", ("sqlite3", "mcap"))
def test_a_ros2_storage_file_alone_reads_like_its_bag_folder(logged, kind):
    storage = next(p for p in logged[kind].iterdir() if p.suffix in (".db3", ".mcap"))
    np.testing.assert_array_equal(read_any(storage, JOINTS).q, read_any(logged[kind], JOINTS).q)


def test_joints_are_matched_by_name_in_the_order_asked(logged):
    swapped = read_any(logged["mcap"], JOINTS[::-1])
    np.testing.assert_array_equal(swapped.q, logged["log"].q[:, ::-1])
    extra = read_any(logged["ros1"], (EXTRA[1],))
    assert np.all(extra.q == 3.0) and np.all(extra.tau == 0.5)


def test_a_urdf_model_gives_its_joint_names(logged):
    pytest.importorskip("pinocchio")
    from rovo.models import from_urdf

    arm = from_urdf(URDF)
    assert arm.joint_names == JOINTS
    np.testing.assert_array_equal(read_any(logged["sqlite3"], arm).q, logged["log"].q)


def test_log_joint_names_of_a_bag_and_of_a_csv(logged):
    assert set(log_joint_names(logged["mcap"])) == set(JOINTS + EXTRA)
    assert log_joint_names(logged["csv"]) == ("q1", "q2")


@pytest.mark.parametrize("kind", BAGS)
def test_a_missing_joint_is_an_error_naming_it(logged, kind):
    with pytest.raises(LogError, match="joint 'wrist_pitch' is missing from message 1"):
        read_any(logged[kind], ("shoulder", "wrist_pitch"))


def test_an_analytic_model_needs_names_when_the_bag_has_extra_joints(logged):
    import rovo

    with pytest.raises(LogError, match="has 4 joints .* but the model has 2; name the joints"):
        read_any(logged["mcap"], rovo.models.load("puma560-2dof"))


def test_several_joint_state_topics_need_a_topic(tmp_path):
    log, ns = make_log(20)
    bag = write_ros2(tmp_path / "two", log, ns, StoragePlugin.MCAP, topics=("/a/joint_states", "/b/joint_states"))
    with pytest.raises(LogError, match="exactly one sensor_msgs/msg/JointState topic, found 2"):
        read_any(bag, JOINTS)
    np.testing.assert_array_equal(read_any(bag, JOINTS, topic="/b/joint_states").q, log.q)
    with pytest.raises(LogError, match="no sensor_msgs/msg/JointState topic '/c'"):
        read_any(bag, JOINTS, topic="/c")


def joint_state(typestore, stamp: int, names, position, effort):
    """One ROS 2 JointState message stamped ``stamp`` (ns)."""
    types = typestore.types
    header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=stamp // 10**9, nanosec=stamp % 10**9),
                                          frame_id="")
    return types["sensor_msgs/msg/JointState"](header=header, name=list(names), position=np.asarray(position, dtype=float),
                                                velocity=np.array([], dtype=float), effort=np.asarray(effort, dtype=float))


def write_with_a_gripper_publisher(path: Path, log: Log, ns, arm_joints=JOINTS) -> Path:
    """``log``'s arm on /joint_states, with a gripper driver's messages (its one joint) between every fourth pair."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Writer2(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store)
        for i, stamp in enumerate(ns.tolist()):
            arm = joint_state(store, stamp, arm_joints, log.q[i, :len(arm_joints)], log.tau[i, :len(arm_joints)])
            writer.write(conn, stamp, store.serialize_cdr(arm, conn.msgtype))
            if i % 4 == 0:
                gripper = joint_state(store, stamp + 1_000_000, ("gripper",), [0.02], [1.5])
                writer.write(conn, stamp + 1_000_000, store.serialize_cdr(gripper, conn.msgtype))
    return path


def test_messages_of_another_publisher_on_the_topic_are_skipped(tmp_path):
    log, ns = make_log(40)
    bag = write_with_a_gripper_publisher(tmp_path / "gripper", log, ns)
    read = read_any(bag, JOINTS)
    np.testing.assert_array_equal(read.q, log.q)
    np.testing.assert_array_equal(read.tau, log.tau)
    np.testing.assert_allclose(read.t, log.t, rtol=0, atol=1e-12)
    gripper = read_any(bag, ("gripper",))
    assert len(gripper.t) == 10 and np.all(gripper.q == 0.02)
    with pytest.raises(LogError, match="topic /joint_states has 1 message with the joints gripper; need at least 2"):
        read_any(write_with_a_gripper_publisher(tmp_path / "short", Log(log.t[:4], log.q[:4], log.tau[:4]), ns[:4]), ("gripper",))


def test_a_message_with_only_some_of_the_joints_is_an_error(tmp_path):
    log, ns = make_log(20)
    bag = write_with_a_gripper_publisher(tmp_path / "half", log, ns, arm_joints=JOINTS[:1])
    with pytest.raises(LogError, match="joint 'elbow' is missing from message 1 of /joint_states"):
        read_any(bag, JOINTS)
    with pytest.raises(LogError, match=r"no message of /joint_states names the joints wrist_pitch \(its messages name: shoulder, gripper\)"):
        read_any(bag, ("wrist_pitch",))


def test_messages_without_effort_are_an_error(tmp_path):
    log, ns = make_log(20)
    bag = write_ros2(tmp_path / "noeffort", log, ns, StoragePlugin.SQLITE3, effort=False)
    with pytest.raises(LogError, match="message 1 of /joint_states has no effort"):
        read_any(bag, JOINTS)


def test_a_folder_that_is_not_a_bag_and_a_missing_bag(tmp_path):
    with pytest.raises(LogError, match="not a ROS 2 bag"):
        read_any(tmp_path, JOINTS)
    with pytest.raises(LogError, match="file not found"):
        read_any(tmp_path / "nothing.mcap", JOINTS)


def estimate(log_path, out, *extra):
    args = ["estimate", str(log_path), "--urdf", str(URDF), "--method", "observer", "--K", "20", "-o", str(out), *extra]
    return runner.invoke(app, args)


@pytest.mark.parametrize("kind", BAGS)
def test_rovo_estimate_from_a_bag_writes_what_it_writes_from_the_csv(logged, kind, tmp_path):
    pytest.importorskip("pinocchio")
    res = estimate(logged["csv"], tmp_path / "from_csv.csv")
    assert res.exit_code == 0, res.output
    res = estimate(logged[kind], tmp_path / "from_bag.csv")
    assert res.exit_code == 0, res.output
    assert (tmp_path / "from_bag.csv").read_text() == (tmp_path / "from_csv.csv").read_text()
    t, v = read_velocities(tmp_path / "from_bag.csv", 2)
    assert np.all(np.isfinite(v)) and t.shape == (400,)


def test_rovo_estimate_with_an_analytic_model_and_named_joints(logged, tmp_path):
    common = ["--model", "puma560-2dof", "--method", "difference"]
    res = runner.invoke(app, ["estimate", str(logged["csv"]), *common, "-o", str(tmp_path / "a.csv")])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["estimate", str(logged["mcap"]), *common, "--joints", "shoulder,elbow", "-o", str(tmp_path / "b.csv")])
    assert res.exit_code == 0, res.output
    a, b = (tmp_path / "a.csv").read_text(), (tmp_path / "b.csv").read_text()
    # the analytic model names no joints (v1, v2); the bag's --joints do
    assert a.startswith("t,v1,v2\n") and b.startswith("t,shoulder.velocity,elbow.velocity\n")
    assert a.split("\n", 1)[1] == b.split("\n", 1)[1]


def test_rovo_estimate_names_a_missing_joint_in_one_line(logged, tmp_path):
    res = runner.invoke(app, ["estimate", str(logged["ros1"]), "--model", "puma560-2dof", "--method", "difference",
                              "--joints", "shoulder,knee", "-o", str(tmp_path / "v.csv")])
    assert res.exit_code == 2
    assert "joint 'knee' is missing" in res.output and len(res.output.strip().splitlines()) == 1
    assert not (tmp_path / "v.csv").exists()
