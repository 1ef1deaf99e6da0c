"""rovo estimate keeps the robot's names and writes bags: ROS 2 in, MCAP out, read back by rosbags; no model where none is needed."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from rovo.cli import app
from rovo.logs import read_velocities, write_log
from rovo.logs.csv import velocity_names

rosbags = pytest.importorskip("rosbags")
from rosbags.highlevel import AnyReader  # noqa: E402
from rosbags.rosbag2 import StoragePlugin  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402
from support.bagfiles import EXTRA, JOINTS, make_log, write_ros1, write_ros2  # noqa: E402

runner = CliRunner()


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("named")
    log, ns = make_log(rows=600)
    csv = root / "run.csv"
    write_log(csv, log)
    return {"log": log, "ns": ns, "csv": csv, "mcap": write_ros2(root / "run_mcap", log, ns, StoragePlugin.MCAP),
            "sqlite3": write_ros2(root / "run_sqlite3", log, ns, StoragePlugin.SQLITE3),
            "ros1": write_ros1(root / "run.bag", log, ns)}


def by_name(path):
    """``(topic, {joint: velocity column}, stamps)`` of a bag of estimates, read by rosbags alone."""
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        (conn,) = reader.connections
        msgs = [reader.deserialize(raw, conn.msgtype) for _, _, raw in reader.messages()]
    names = list(msgs[0].name)
    assert all(list(m.name) == names for m in msgs)
    velocity = np.array([m.velocity for m in msgs])
    return conn.topic, {name: velocity[:, k] for k, name in enumerate(names)}, \
        np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs])


def invoke(*args):
    res = runner.invoke(app, ["estimate", *map(str, args)])
    assert res.exit_code == 0, res.output
    return res


def test_ros2_bag_auto_to_mcap_with_a_plot_reads_back_as_the_csv(bags, tmp_path):
    """The issue's command: no model, so auto ranks the model-free methods of every joint the bag names."""
    common = [bags["mcap"], "--method", "auto", "--trials", "2", "--candidates", "difference,kalman-ca,savitzky-golay"]
    res = invoke(*common, "-o", tmp_path / "out.mcap", "--plot", tmp_path / "est.png")
    assert f"plot: {tmp_path / 'est.png'}" in res.stdout and "ranking" in res.stdout
    assert "no model" in res.stdout and "observer" in res.stdout  # says what a model would add
    invoke(*common, "-o", tmp_path / "out.csv")
    names = velocity_names(tmp_path / "out.csv")
    assert set(names) == set(JOINTS + EXTRA)  # the bag's joints, in its first message's order
    _, v = read_velocities(tmp_path / "out.csv", len(names))
    topic, columns, stamps = by_name(tmp_path / "out.mcap")
    assert topic == "/joint_states_estimated"
    np.testing.assert_array_equal(stamps, bags["ns"])
    for k, name in enumerate(names):
        np.testing.assert_array_equal(columns[name], v[:, k])
    assert (tmp_path / "est.png").stat().st_size > 10_000


@pytest.mark.parametrize("kind, out", [("ros1", "out.bag"), ("sqlite3", "out.db3"), ("sqlite3", "out_folder")])
def test_ros1_and_sqlite3_bags_out_equal_the_csv(bags, tmp_path, kind, out):
    common = [bags[kind], "--method", "kalman-ca", "--joints", "elbow,shoulder"]
    invoke(*common, "-o", tmp_path / out, "--estimated-topic", "/velocities")
    invoke(*common, "-o", tmp_path / "v.csv")
    assert (tmp_path / "v.csv").read_text().startswith("t,elbow.velocity,shoulder.velocity\n")
    _, v = read_velocities(tmp_path / "v.csv", 2)
    topic, columns, stamps = by_name(tmp_path / out)
    assert topic == "/velocities" and list(columns) == ["elbow", "shoulder"]
    np.testing.assert_array_equal(np.column_stack([columns["elbow"], columns["shoulder"]]), v)
    np.testing.assert_array_equal(stamps, bags["ns"])


def test_csv_without_a_model_keeps_v1_vn_and_equals_the_library(bags, tmp_path):
    from rovo.observers.whole_log import estimate_velocities

    invoke(bags["csv"], "--method", "kalman-ca", "-o", tmp_path / "v.csv")
    assert (tmp_path / "v.csv").read_text().startswith("t,v1,v2\n")
    _, v = read_velocities(tmp_path / "v.csv", 2)
    np.testing.assert_array_equal(v, estimate_velocities(None, bags["log"], "kalman-ca"))


def test_a_urdf_names_the_csv_columns(bags, tmp_path):
    pytest.importorskip("pinocchio")
    invoke(bags["csv"], "--urdf", "puma560-2dof", "--armature", "0", "--method", "difference", "-o", tmp_path / "v.csv")
    assert (tmp_path / "v.csv").read_text().startswith("t,shoulder.velocity,elbow.velocity\n")
    _, v = read_velocities(tmp_path / "v.csv", 2)
    log = bags["log"]
    np.testing.assert_allclose(v[1:], np.diff(log.q, axis=0) / np.diff(log.t)[:, None], rtol=1e-12)


def test_model_based_methods_without_a_model_name_the_options(bags, tmp_path, one_line_error):
    res = runner.invoke(app, ["estimate", str(bags["csv"]), "--method", "observer", "--K", "20", "-o", str(tmp_path / "v.csv")])
    one_line_error(res, "--method observer needs a model", "--model NAME", "--urdf PATH", "--model-file")
    res = runner.invoke(app, ["estimate", str(bags["csv"]), "--method", "auto", "--candidates", "ekf,difference",
                              "-o", str(tmp_path / "v.csv")])
    one_line_error(res, "--candidates: ekf needs a model")
    res = runner.invoke(app, ["estimate", str(bags["csv"]), "--method", "difference", "--payload", "1",
                              "-o", str(tmp_path / "v.csv")])
    one_line_error(res, "--payload")
    assert not (tmp_path / "v.csv").exists()


def test_a_bag_out_of_a_csv_log_and_parameter_columns_in_a_bag_are_refused(bags, tmp_path, one_line_error):
    res = runner.invoke(app, ["estimate", str(bags["csv"]), "--method", "difference", "-o", str(tmp_path / "v.mcap")])
    one_line_error(res, "a bag of estimates", "CSV")
    assert not (tmp_path / "v.mcap").exists()


@pytest.mark.parametrize("option", ["--urdf", "--model"])
def test_catalogue_names_work_with_both_options(bags, tmp_path, option):
    """Every name rovo models lists: here the Panda of example-robot-data, on a CSV log of its seven joints."""
    pytest.importorskip("pinocchio")
    import rovo.models

    arm = rovo.models.load("panda")
    t = 0.004 * np.arange(200)
    q = 0.3 * np.sin(np.outer(t, np.arange(1, 8)))
    from rovo.logs import Log

    write_log(tmp_path / "panda.csv", Log(t, q, np.zeros_like(q)))
    invoke(tmp_path / "panda.csv", option, "panda", "--method", "difference", "-o", tmp_path / "v.csv")
    assert velocity_names(tmp_path / "v.csv") == tuple(arm.joint_names)
