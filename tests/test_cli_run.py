"""`rovo run`: progress lines when piped, --quiet, --seeds, --jobs (processes give the serial results)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from rovo.cli import app, parse_seeds
from rovo.studies.thesis import servo

runner = CliRunner()
SRC = str(Path(__file__).resolve().parents[1] / "src")


def rovo_cli(*args, env=None) -> subprocess.CompletedProcess:
    """``python -m rovo ARGS`` with stdout and stderr captured (so stderr is not a terminal)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")]), **(env or {})}
    return subprocess.run([sys.executable, "-m", "rovo", *args], capture_output=True, text=True, env=env, timeout=600)


def test_piped_run_prints_plain_status_lines(tmp_path):
    res = rovo_cli("run", "servo", "--out", str(tmp_path / "run"), env={"ROVO_HEARTBEAT_S": "0.2"})
    assert res.returncode == 0, res.stderr
    lines = res.stderr.splitlines()
    stamp = r"^\[\s*[\d.]+ s\] "
    assert all(re.match(stamp, line) for line in lines), lines
    assert re.match(stamp + "running 1 experiment on 1 process$", lines[0])
    assert any(re.match(stamp + r"servo: started$", line) for line in lines)
    # the heartbeat: what the experiment is doing and for how long
    assert any(re.match(stamp + r"servo: \d+ %, .* so far$", line) for line in lines), lines
    assert any(re.match(stamp + r"servo: done in [\d.]+ s \(1 of 1 done\)$", line) for line in lines)
    assert any(re.match(stamp + r"report: done in [\d.]+ s \(.*report.html\)$", line) for line in lines)
    assert "\x1b[" not in res.stderr  # no terminal control codes in a log


def test_quiet_run_prints_nothing_on_stderr(tmp_path):
    res = rovo_cli("run", "servo", "--out", str(tmp_path / "run"), "--quiet", env={"ROVO_HEARTBEAT_S": "0.2"})
    assert res.returncode == 0 and res.stderr == ""
    assert (tmp_path / "run" / "report.html").is_file()


@pytest.mark.parametrize("text, seeds", [("3", [3]), ("0-3", [0, 1, 2, 3]), ("0,5,2-3", [0, 5, 2, 3]), ("1-2,2", [1, 2])])
def test_parse_seeds(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("args, words", [
    (["--seeds", "a-b"], "--seeds must be seeds and ranges"),
    (["--seeds", "5-2"], "a range must go up"),
    (["--seeds", "0-2", "--seed", "1"], "not both"),
    (["--jobs", "0"], "--jobs must be >= 1"),
])
def test_bad_run_options_are_one_line_errors(args, words):
    res = runner.invoke(app, ["run", "servo", *args, "--json"])
    assert res.exit_code == 2 and words in res.stderr and res.stderr.count("\n") == 1


def test_seeds_give_medians_over_the_seeds():
    res = runner.invoke(app, ["run", "servo", "--seeds", "0-2", "--json", "--quiet"])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert payload["experiment"] == "servo" and payload["seeds"] == [0, 1, 2]
    single = servo.run([0, 1, 2])
    expected = np.median(single.metrics["reduced-order-noisy"]["vel_est_rms_deg_s"], axis=0)
    np.testing.assert_allclose(payload["methods"]["reduced-order-noisy"]["vel_est_rms_deg_s"], expected)
