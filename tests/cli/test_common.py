"""What every command shares: --version, messages in option terms, seeds and out folders checked before the work,
out folders written whole, Ctrl-C while the command line loads."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import rovo
from support.command import rovo_command
from rovo._util.atomic import MARKER
from rovo.cli import app, in_option_terms

runner = CliRunner()


def test_version():
    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0 and res.stdout == f"rovo {rovo.__version__}\n"


@pytest.mark.parametrize("message, expected", [
    ("K_f must be positive on every joint", "--Kf must be positive on every joint"),
    ("method 'filtered-difference' needs K_f", "--method filtered-difference needs --Kf"),
    ("use a smaller gain or discretisation='zoh'", "use a smaller gain or --discretisation zoh"),
    ("K * dt < 2; K_fx and OK stay", "--K * dt < 2; K_fx and OK stay"),
])
def test_messages_in_option_terms(message, expected):
    options = {"K": "--K", "K_f": "--Kf", "method": "--method", "discretisation": "--discretisation"}
    assert in_option_terms(message, options) == expected


# --- refused before the work ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "args, option",
    [
        (["run", "tracking", "--seed", "-1"], "--seed"),
        (["noise", "--synthesize", "--out", "logs", "--seed", "-1"], "--seed"),
        (["identify", "--synthesize", "--model", "puma560-2dof", "--out", "logs", "--seed", "-1"], "--seed"),
        (["stability", "--model", "puma560-2dof-payload", "--K", "100,100", "--vmax", "2", "--theorem", "1",
          "--empirical", "--seed", "-1"], "--seed"),
        (["tune", "tracking", "--method", "observer", "--sampler-seed", "-1"], "--sampler-seed"),
    ],
)
def test_negative_seeds_are_refused_before_the_work(tmp_path, monkeypatch, must_not_run, one_line_error, args, option):
    monkeypatch.chdir(tmp_path)
    one_line_error(runner.invoke(app, args), f"{option} must be >= 0, got -1")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", [["run", "tracking"], ["tune", "tracking", "--method", "observer"]])
def test_run_and_tune_refuse_a_file_as_out_before_working(tmp_path, must_not_run, command, one_line_error):
    out = tmp_path / "results.csv"
    out.write_text("a file\n")
    one_line_error(runner.invoke(app, [*command, "--out", str(out)]), "not a directory")
    assert out.read_text() == "a file\n"


def _position_log(path):
    t = np.arange(1200) / 150.0
    q = 0.1 * np.sin(t) + 1e-3 * np.random.default_rng(0).standard_normal(t.size)
    path.write_text("t,q1\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(t.tolist(), q.tolist())))
    return path


def test_noise_and_identify_refuse_an_out_folder_holding_their_input(tmp_path, one_line_error):
    log = _position_log(tmp_path / "log.csv")
    one_line_error(runner.invoke(app, ["noise", str(log), "--out", str(tmp_path)]), "contains the input file")
    res = runner.invoke(app, ["identify", str(log), "--model", "puma560-2dof", "--params", "f1", "--out", str(tmp_path)])
    one_line_error(res, "contains the input file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv"]


# --- out folders: written whole ---------------------------------------------------------------------


def test_an_out_folder_is_written_whole_and_replaced_by_the_next_run(tmp_path):
    log = _position_log(tmp_path / "log.csv")
    out = tmp_path / "noise"
    for band in ("30,75", "40,75"):
        res = runner.invoke(app, ["noise", str(log), "--band", band, "--json", "--out", str(out)])
        assert res.exit_code == 0, res.output
        assert sorted(p.name for p in out.iterdir()) == [MARKER, "noise.json", "noise_density.png", "noise_psd.png"]
        assert json.loads((out / "noise.json").read_text())["band_hz"][0] == float(band.split(",")[0])
        assert json.loads(res.stdout)["figures"] == [str(out / "noise_psd.png"), str(out / "noise_density.png")]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv", "noise"]


# --- Ctrl-C while loading ------------------------------------------------------------------------------------------


def _handlers_installed(pid: int) -> bool:
    """Whether rovo's SIGTERM handler is in place (Python itself catches SIGINT from its start, SIGTERM only rovo)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True
    caught = next(int(line.split()[1], 16) for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(caught >> (signal.SIGTERM - 1) & 1)


@pytest.mark.parametrize("delay", [0.0, 0.02, 0.05, 0.1, 0.25])
def test_ctrl_c_while_the_command_line_loads_ends_in_one_line(delay):
    if not Path("/proc/self/status").exists():
        pytest.skip("needs /proc to see when rovo's handlers are in place")
    proc = subprocess.Popen([*rovo_command(), "models"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    while proc.poll() is None and not _handlers_installed(proc.pid):
        time.sleep(0.0005)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:
        pytest.skip("the command ended before the signal")
    assert proc.returncode == 130 and err.decode() == "interrupted\n", (proc.returncode, err.decode())
