"""``rovo estimate LOGS... --out DIR``: one estimate per log, the same bytes wherever the logs ran.

The reference of every batch is the command on one log (``rovo estimate LOG
-o FILE``); a Dask ``LocalCluster`` with two workers (``processes=False``:
threads in this process, which start in a second, where worker processes
take several on two shared cores) stands for a cluster.
"""

from __future__ import annotations

import socket
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

import rovo
from rovo.cli import app
from rovo.logs import Log, write_log

runner = CliRunner()
MODEL = ["--model", "puma560-2dof", "--method", "observer", "--K", "20,20"]


def _log(path, seed: int, n: int = 150):
    """A log of the PUMA whose torque is its inverse dynamics along a smooth motion, with position noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.004
    w = 1.0 + seed
    q = np.column_stack([0.5 * np.sin(w * t), 0.3 * np.cos(0.5 * w * t)])
    v = np.column_stack([0.5 * w * np.cos(w * t), -0.15 * w * np.sin(0.5 * w * t)])
    a = np.column_stack([-0.5 * w**2 * np.sin(w * t), -0.075 * w**2 * np.cos(0.5 * w * t)])
    tau = rovo.models.load("puma560-2dof").inverse_dynamics(q, v, a)
    write_log(path, Log(t, q + 1e-4 * rng.standard_normal(q.shape), tau))
    return path


@pytest.fixture
def logs(tmp_path):
    folder = tmp_path / "logs"
    folder.mkdir()
    good = [_log(folder / f"run{k}.csv", k) for k in (1, 2, 3)]
    bad = folder / "run2b.csv"
    bad.write_text("t,q1,q2,tau1,tau2\n0,1,2\n")
    return [good[0], good[1], bad, good[2]]  # the bad log in the middle


def _single(log, tmp_path) -> bytes:
    out = tmp_path / f"single_{log.stem}.csv"
    res = runner.invoke(app, ["estimate", str(log), "-o", str(out), *MODEL])
    assert res.exit_code == 0, res.output
    return out.read_bytes()


def test_each_log_as_alone_and_a_failed_log_does_not_stop_the_rest(logs, tmp_path):
    out = tmp_path / "est"
    res = runner.invoke(app, ["estimate", *map(str, logs), "--out", str(out), *MODEL])
    assert res.exit_code == 1, res.output  # one log failed
    assert sorted(p.name for p in out.iterdir()) == ["run1.csv", "run2.csv", "run3.csv"]
    for log in (logs[0], logs[1], logs[3]):
        assert (out / log.name).read_bytes() == _single(log, tmp_path)
    assert f"error: {logs[2]}" in res.output and "fields" in res.output  # which, and why
    assert "estimated 3 of 4 logs" in res.output and "1 failed: run2b.csv" in res.output


def test_folders_and_patterns(logs, tmp_path):
    folder = logs[0].parent
    by_folder, by_pattern = tmp_path / "a", tmp_path / "b"
    assert runner.invoke(app, ["estimate", str(folder), "--out", str(by_folder), *MODEL]).exit_code == 1
    res = runner.invoke(app, ["estimate", str(folder / "run[13].csv"), "--out", str(by_pattern), *MODEL])
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in by_folder.iterdir()) == ["run1.csv", "run2.csv", "run3.csv"]
    assert sorted(p.name for p in by_pattern.iterdir()) == ["run1.csv", "run3.csv"]
    assert (by_folder / "run3.csv").read_bytes() == (by_pattern / "run3.csv").read_bytes()


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        assert len(c.workers) == 2
        yield c.scheduler_address


def test_on_a_dask_cluster_the_same_bytes_as_jobs_1(logs, tmp_path, cluster):
    here, there = tmp_path / "here", tmp_path / "there"
    first = runner.invoke(app, ["estimate", *map(str, logs), "--out", str(here), "--jobs", "1", *MODEL])
    second = runner.invoke(app, ["estimate", *map(str, logs), "--out", str(there), "--scheduler", cluster, *MODEL])
    assert first.exit_code == second.exit_code == 1, second.output
    assert "on the Dask cluster" in second.output and f"error: {logs[2]}" in second.output
    names = sorted(p.name for p in here.iterdir())
    assert names == sorted(p.name for p in there.iterdir()) == ["run1.csv", "run2.csv", "run3.csv"]
    for name in names:
        assert (here / name).read_bytes() == (there / name).read_bytes()


@pytest.mark.slow
def test_local_processes_the_same_bytes_as_jobs_1(logs, tmp_path):
    here, there = tmp_path / "here", tmp_path / "there"
    assert runner.invoke(app, ["estimate", *map(str, logs), "--out", str(here), *MODEL]).exit_code == 1
    res = runner.invoke(app, ["estimate", *map(str, logs), "--out", str(there), "--jobs", "2", *MODEL])
    assert res.exit_code == 1 and "in 2 processes" in res.output, res.output
    for name in ("run1.csv", "run2.csv", "run3.csv"):
        assert (here / name).read_bytes() == (there / name).read_bytes()


def test_two_logs_of_one_name_are_refused(tmp_path, one_line_error):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    res = runner.invoke(app, ["estimate", str(_log(a / "run.csv", 1)), str(_log(b / "run.csv", 2)),
                              "--out", str(tmp_path / "est"), *MODEL])
    one_line_error(res, "--out", str(a / "run.csv"), str(b / "run.csv"), "run.csv")
    assert not (tmp_path / "est").exists()


def test_out_inside_an_input_folder_is_refused(logs, one_line_error):
    folder = logs[0].parent
    res = runner.invoke(app, ["estimate", str(folder), "--out", str(folder / "est"), *MODEL])
    one_line_error(res, "--out", "inside the input folder")
    assert not (folder / "est").exists()


@pytest.mark.parametrize("extra, words", [
    (["-o", "x.csv"], ("-o", "--out DIR")),
    ([], ("--out DIR",)),
    (["--out", "est", "--jobs", "0"], ("--jobs", ">= 1")),
    (["--out", "est", "--jobs", "2", "--scheduler", "tcp://127.0.0.1:1"], ("--jobs", "--scheduler", "not both")),
])
def test_batch_options_checked_before_any_work(logs, tmp_path, monkeypatch, one_line_error, extra, words):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["estimate", str(logs[0]), str(logs[1]), *extra, *MODEL])
    one_line_error(res, *words)
    assert not (tmp_path / "est").exists() and not (tmp_path / "x.csv").exists()


def test_without_dask_a_clear_error(logs, tmp_path, monkeypatch, one_line_error):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    res = runner.invoke(app, ["estimate", *map(str, logs), "--out", str(tmp_path / "est"),
                              "--scheduler", "tcp://127.0.0.1:8786", *MODEL])
    one_line_error(res, "--scheduler", "pip install 'rovo[cluster]'")


def test_no_scheduler_at_the_address_a_clear_error(logs, tmp_path, monkeypatch, one_line_error):
    pytest.importorskip("distributed")
    from rovo._util import pool

    monkeypatch.setattr(pool, "CONNECT_TIMEOUT_S", 1.0)
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    res = runner.invoke(app, ["estimate", *map(str, logs), "--out", str(tmp_path / "est"),
                              "--scheduler", f"tcp://127.0.0.1:{port}", *MODEL])
    one_line_error(res, "--scheduler", f"127.0.0.1:{port}", "no Dask scheduler answers")
    assert not any((tmp_path / "est").glob("*.csv"))
