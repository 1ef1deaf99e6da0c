"""No output replaces anything but a regular file of rovo's or an absent path, and none lands inside an input.

Through the real ``rovo`` entry point, in subprocesses: a ROS 2 bag is a
folder, and an output inside it would destroy it; a FIFO, a device or a
descriptor name is written into, never renamed over; a socket is refused;
the temporaries of a killed run are removed by the next write into the
same folder, whatever their target's name.
"""

from __future__ import annotations

import os
import socket
import stat
import threading

import numpy as np
import pytest

from rovo._util.atomic import atomic_directory, output_kind, remove_stale
from rovo.logs import Log, write_log
from rovo.logs.readers import read_any

rosbags = pytest.importorskip("rosbags")
from support.bagfiles import JOINTS, make_log, write_ros2  # noqa: E402
from rosbags.rosbag2 import StoragePlugin  # noqa: E402

DIFFERENCE = ["--model", "puma560-2dof", "--joints", ",".join(JOINTS), "--method", "difference"]


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("bags")
    log, ns = make_log(60)
    return {plugin: write_ros2(root / f"run_{plugin.name.lower()}", log, ns, plugin)
            for plugin in (StoragePlugin.MCAP, StoragePlugin.SQLITE3)}


def _contents(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _storage(bag):
    return next(p for p in bag.iterdir() if p.suffix in (".db3", ".mcap"))


@pytest.mark.parametrize("plugin", [StoragePlugin.MCAP, StoragePlugin.SQLITE3])
def test_no_output_lands_inside_a_bag_folder(bags, plugin, rovo_cli, cli_error):
    bag = bags[plugin]
    before, log_before = _contents(bag), read_any(bag, JOINTS)
    storage = _storage(bag)
    attempts = [
        ["estimate", bag, *DIFFERENCE, "-o", bag / storage.name],       # the bag's own storage file
        ["estimate", bag, *DIFFERENCE, "-o", bag / f"{bag.name}.mcap"],
        ["estimate", bag, *DIFFERENCE, "-o", bag / "metadata.yaml"],
        ["estimate", bag, *DIFFERENCE, "-o", bag / "v.csv"],             # any file inside it
        ["estimate", storage, *DIFFERENCE, "-o", bag / "v.csv"],         # the bag given by its storage file
        ["inspect", bag, "--joints", ",".join(JOINTS), "--repair", "-o", bag / "x.db3"],
    ]
    for args in attempts:
        for extra in ([], ["--force"]):  # --force never makes an input an output
            cli_error(rovo_cli(*args, *extra), "input folder")
    assert _contents(bag) == before
    np.testing.assert_array_equal(read_any(bag, JOINTS).q, log_before.q)


def test_a_fifo_is_written_into_and_stays_a_fifo(bags, tmp_path, rovo_cli):
    fifo = tmp_path / "velocities.fifo"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_text()))
    reader.start()
    proc = rovo_cli("estimate", bags[StoragePlugin.MCAP], *DIFFERENCE, "-o", fifo)
    reader.join(timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert stat.S_ISFIFO(fifo.lstat().st_mode)
    assert received and received[0].startswith("t,shoulder.velocity,elbow.velocity\n") and received[0].count("\n") == 61


def test_a_character_device_is_written_into_and_stays_a_device(bags, tmp_path, rovo_cli):
    if os.geteuid() != 0:
        pytest.skip("making a device node needs root")
    null = tmp_path / "null"  # a second /dev/null: the system's own is never put at risk
    os.mknod(null, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    proc = rovo_cli("estimate", bags[StoragePlugin.MCAP], *DIFFERENCE, "-o", null)
    assert proc.returncode == 0, proc.stderr
    assert stat.S_ISCHR(null.lstat().st_mode) and null.lstat().st_rdev == os.makedev(1, 3)
    assert [p.name for p in tmp_path.iterdir()] == ["null"]


def test_dev_stdout_gets_the_csv_and_the_status_line_goes_to_stderr(bags, rovo_cli):
    proc = rovo_cli("estimate", bags[StoragePlugin.MCAP], *DIFFERENCE, "-o", "/dev/stdout")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("t,shoulder.velocity,elbow.velocity\n") and proc.stdout.count("\n") == 61
    assert "wrote 60 estimates to /dev/stdout" in proc.stderr
    assert os.path.islink("/dev/stdout") or stat.S_ISCHR(os.lstat("/dev/stdout").st_mode)


def test_a_socket_is_refused_and_left_alone(bags, tmp_path, rovo_cli, cli_error):
    path = tmp_path / "s.sock"
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind(str(path))
        for extra in ([], ["--force"]):
            cli_error(rovo_cli("estimate", bags[StoragePlugin.MCAP], *DIFFERENCE, "-o", path, *extra),
                      "neither a regular file nor a stream")
        assert stat.S_ISSOCK(path.lstat().st_mode)


def test_output_kinds(tmp_path):
    (tmp_path / "f").write_text("x")
    (tmp_path / "d").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "f")
    (tmp_path / "dangling").symlink_to(tmp_path / "nothing")
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "to_fifo").symlink_to(tmp_path / "fifo")
    kinds = {name: output_kind(tmp_path / name) for name in ("f", "d", "link", "dangling", "fifo", "to_fifo", "absent")}
    assert kinds == {"f": "file", "d": "directory", "link": "link", "dangling": "link", "fifo": "stream",
                     "to_fifo": "stream", "absent": "absent"}
    assert output_kind("/dev/null") == "stream" and output_kind("/dev/stdout") == "stream"
    assert output_kind("/proc/self/fd/1") == "stream" and output_kind(tmp_path / "f" / "below") == "absent"


def _dead_pid() -> int:
    pid = os.getpid() + 10_000
    while True:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return pid
        except PermissionError:
            pass
        pid += 1


def test_temporaries_of_a_killed_run_are_removed_by_the_next_write_into_the_folder(tmp_path, rovo_cli):
    runs = tmp_path / "runs"
    runs.mkdir()
    dead = _dead_pid()
    # what a SIGKILLed `rovo run tracking` leaves: its folder, named after the time it started, half built
    killed = runs / f".tracking-seed0-20261218-101010.rovo-{dead}.k2j4h5ab.tmp"
    killed.mkdir()
    (killed / "metrics.json").write_text("{")
    stale_file = runs / f".v.csv.rovo-{dead}.abcdefgh.tmp"
    stale_file.write_text("half")
    live = runs / f".other.rovo-{os.getpid()}.abcdefgh.tmp"  # a writer still running: kept
    live.write_text("")
    foreign = runs / ".notes.12.abc.tmp"  # not rovo's (no tag, another name): kept
    foreign.write_text("")
    proc = rovo_cli("noise", "--synthesize", "--out", runs / "noise", "--ensembles", "1", "--duration", "1")
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in runs.iterdir()) == sorted(["noise", live.name, foreign.name])


def test_remove_stale_sweeps_tagged_temporaries_of_any_target(tmp_path):
    dead = _dead_pid()
    other = tmp_path / f".run-seed0-20261218.rovo-{dead}.abcdefgh.tmp"
    other.mkdir()
    assert remove_stale(tmp_path / "new") == [other]
    with atomic_directory(tmp_path / "new") as build:
        assert build.name.startswith(f".new.rovo-{os.getpid()}.")


def test_the_missing_folder_of_an_output_is_named_as_a_file_when_it_is_one(tmp_path, rovo_cli, cli_error):
    t = np.arange(20) * 0.004
    log = tmp_path / "a.csv"
    write_log(log, Log(t, np.column_stack([np.sin(t), t]), np.zeros((20, 2))))
    cli_error(rovo_cli("estimate", log, "--model", "puma560-2dof", "--method", "difference", "-o", log / "x.csv"),
              "'" + str(log) + "' is a file, not a directory")
