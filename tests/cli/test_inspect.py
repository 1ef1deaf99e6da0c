"""``rovo inspect`` and the log checks every command shares, through the real ``rovo`` entry point.

The cases a new user met: a log with a long gap (the torque residual spanned
it, identify's fits too, and a 1e6 s jump asked for gigabytes), timestamps
closer than a nanosecond, logs too short or at rest, bags with an unset first
stamp, a joint named twice or a corrupt file: one line naming the cause, no
traceback, memory bounded by the rows.
"""

from __future__ import annotations

import json
import resource
import subprocess

import numpy as np
import pytest

import rovo
from support.command import rovo_command
from rovo.studies.excitation import synthesize_logs
from rovo.logs.inspection import inspect_log
from rovo.logs import Log, write_log

PUMA = rovo.models.load("puma560-2dof")


@pytest.fixture(scope="module")
def excitation():
    """A 12 s excitation log of the PUMA 2-DOF (exact model, chapter-3 noise)."""
    return synthesize_logs(PUMA, n_logs=1, duration=12.0, seed=0)[0].log


def _rows(log: Log, keep) -> Log:
    return Log(log.t[keep], log.q[keep], log.tau[keep])


@pytest.mark.parametrize("missing", [100, 1250])
def test_the_torque_residual_does_not_span_a_gap(excitation, missing):
    whole = inspect_log(excitation, PUMA).residual_relative
    cut = inspect_log(_rows(excitation, np.r_[0:1000, 1000 + missing:len(excitation)]), PUMA)
    # before, 100 missing rows gave 32 % and 21 %, and a 5 s gap 65 %: the spline across the gap was taken for motion
    assert np.all(cut.residual_relative < 0.05) and np.all(cut.residual_relative < 3 * whole)
    assert any("split at 1 gap" in line for line in cut.residual_split)


def test_identify_splits_at_a_gap_and_reports_it(excitation):
    from rovo.identification import identify

    cut = _rows(excitation, np.r_[0:1500, 1600:len(excitation)])
    result = identify(PUMA, [cut], ["f1", "f2"], warn=False)
    np.testing.assert_allclose(result.estimate, [27.6, 4.54], rtol=0.02)
    assert any("split at 1 gap" in note for note in result.notes) and len(result.fits) == 2


def _max_rss_mb(proc_args, **kwargs) -> tuple[subprocess.CompletedProcess, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    proc = subprocess.run([*rovo_command(), *map(str, proc_args)], capture_output=True, text=True, timeout=300, **kwargs)
    after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return proc, max(after, before) / 1024


@pytest.mark.parametrize("command", [["inspect", "--model", "puma560-2dof"], ["identify", "--model", "puma560-2dof",
                                                                            "--params", "f1,f2", "--json"]])
def test_memory_is_bounded_by_the_rows_not_by_a_time_gap(excitation, tmp_path, command):
    t = excitation.t.copy()
    t[1500:] += 1e6  # a jump of 11.6 days: the resampling grid used to span it (1.86 GiB asked)
    path = tmp_path / "jump.csv"
    write_log(path, Log(t, excitation.q, excitation.tau))
    proc, rss = _max_rss_mb([command[0], path, *command[1:]])
    assert proc.returncode == 0, proc.stderr
    assert rss < 1000, f"{rss:.0f} MB for a 3,000-row log"  # a whole interpreter with NumPy, SciPy: ~150 MB
    if command[0] == "identify":
        assert any("split at 1 gap" in note for note in json.loads(proc.stdout)["notes"])
    else:
        assert "split at 1 gap" in proc.stdout


def test_a_period_below_a_nanosecond_is_named(tmp_path, rovo_cli, cli_error):
    path = tmp_path / "tiny.csv"
    path.write_text("t,q1,q2,tau1,tau2\n0,0,0,0,0\n5e-324,0,0,0,0\n0.004,0,0,0,0\n")
    cli_error(rovo_cli("inspect", path, "--model", "puma560-2dof"), "row 2", "at least 1e-09 s apart")


@pytest.mark.parametrize("rows", [2, 5, 7])
def test_a_log_too_short_to_measure_says_so(tmp_path, rows, rovo_cli, cli_error):
    t = np.arange(rows) * 0.004
    path = tmp_path / "short.csv"
    write_log(path, Log(t, np.column_stack([np.sin(t), np.cos(t)]), np.zeros((rows, 2))))
    for args in (["inspect", path], ["estimate", path, "--model", "puma560-2dof", "--method", "auto", "-o", tmp_path / "v.csv"]):
        cli_error(rovo_cli(*args), f"the log has {rows} distinct rows", "at least 8")


def test_a_log_at_rest_says_so(tmp_path, rovo_cli, cli_error):
    path = tmp_path / "rest.csv"
    write_log(path, Log(np.arange(100) * 0.004, np.tile([0.1, 0.2], (100, 1)), np.zeros((100, 2))))
    cli_error(rovo_cli("inspect", path), "every row after the first repeats its position", "did not move")


# --- bags --------------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def bag_kit():
    pytest.importorskip("rosbags")
    from support.bagfiles import JOINTS, make_log, write_ros2
    from rosbags.rosbag2 import StoragePlugin

    return JOINTS, make_log, write_ros2, StoragePlugin


def test_a_bag_whose_first_stamp_is_zero_drops_that_message_with_a_warning(tmp_path, bag_kit, rovo_cli):
    joints, make_log, write_ros2, plugin = bag_kit
    log, ns = make_log(60)
    ns = ns.copy()
    ns[0] = 0  # the driver's first message, before its clock was set
    bag = write_ros2(tmp_path / "zero", log, ns, plugin.MCAP)
    proc = rovo_cli("estimate", bag, "--model", "puma560-2dof", "--joints", ",".join(joints), "--method", "difference",
                    "-o", tmp_path / "v.csv")
    assert proc.returncode == 0, proc.stderr
    assert "warning:" in proc.stderr and "empty header stamp (0) among stamped ones; dropped" in proc.stderr
    t, _ = rovo.logs.read_velocities(tmp_path / "v.csv", 2)
    assert t.shape == (59,) and t[-1] < 1.0  # not a first period of 1.7e9 s


def test_a_joint_named_twice_in_a_message_is_refused(tmp_path, bag_kit, rovo_cli, cli_error):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = store.types
    path = tmp_path / "twice"
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store)
        for i in range(10):
            stamp = 1_700_000_000_000_000_000 + i * 4_000_000
            header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=stamp // 10**9,
                                                  nanosec=stamp % 10**9), frame_id="")
            msg = types["sensor_msgs/msg/JointState"](header=header, name=["j1", "j2", "j1"],
                                                      position=np.array([0.1, 0.2, 0.3]), velocity=np.array([], dtype=float),
                                                      effort=np.array([1.0, 2.0, 3.0]))
            writer.write(conn, stamp, store.serialize_cdr(msg, conn.msgtype))
    cli_error(rovo_cli("inspect", path, "--joints", "j1,j2"), "names j1 more than once")


def test_a_corrupt_mcap_is_reported_as_corrupt(tmp_path, bag_kit, rovo_cli, cli_error):
    joints, make_log, write_ros2, plugin = bag_kit
    log, ns = make_log(40)
    bag = write_ros2(tmp_path / "ok", log, ns, plugin.MCAP)
    storage = next(bag.glob("*.mcap"))
    data = bytearray(storage.read_bytes())
    from rovo.logs.readers import read_any

    for offset in range(len(data) - 200, len(data) - 16):  # a record length in the summary, set far beyond the file
        storage.write_bytes(bytes(data[:offset] + b"\xff" * 7 + b"\x7f" + data[offset + 8:]))
        try:
            read_any(storage, joints)
        except rovo.logs.LogError as exc:
            if "more memory than there is" in str(exc):
                break
    else:
        pytest.fail("no offset made the reader ask for too much memory")
    cli_error(rovo_cli("inspect", storage, "--joints", ",".join(joints)), "corrupt or truncated")
