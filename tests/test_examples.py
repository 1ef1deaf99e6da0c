"""The examples/ folder: its log is what its script writes, its streaming script and ``rovo estimate`` run on it."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

import rovo
from rovo.cli import app
from rovo.logs import read_velocities

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
LOG, TRUTH = EXAMPLES / "puma560_2dof.csv", EXAMPLES / "puma560_2dof_truth.csv"


def run_script(name: str, *args) -> str:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, str(EXAMPLES / name), *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=120, cwd=ROOT.parent)
    assert done.returncode == 0, done.stderr
    return done.stdout


def rms_after(v, truth, t, start=1.0):
    late = t >= start
    return np.sqrt(np.mean((v[late] - truth[late]) ** 2, axis=0))


def test_the_example_log_is_small_and_is_what_its_script_writes(tmp_path):
    run_script("make_example_log.py", tmp_path)
    for path in (LOG, TRUTH):
        assert path.stat().st_size < 200_000
        with open(path) as committed, open(tmp_path / path.name) as fresh:
            assert committed.readline() == fresh.readline()  # the header
            np.testing.assert_allclose(np.loadtxt(committed, delimiter=","), np.loadtxt(fresh, delimiter=","),
                                       rtol=0, atol=1e-9)
    log = rovo.read_log(LOG, 2)
    assert len(log) == 1001 and np.allclose(np.diff(log.t), 0.004)


def test_the_streaming_example_prints_the_errors_of_the_whole_log_estimates():
    out = run_script("stream_estimator.py")
    errors = {label: np.array(values.split(), dtype=float)
              for label, values in re.findall(r"^(observer|backward difference).*RMS error after 1 s ([\d.e\- ]+) rad/s",
                                              out, flags=re.M)}
    assert set(errors) == {"observer", "backward difference"}, out
    model = rovo.models.load("puma560-2dof")
    log = rovo.read_log(LOG, 2)
    _, truth = read_velocities(TRUTH, 2)
    offline = {"observer": rovo.estimate(model, log, "observer", K=20.0),
               "backward difference": rovo.estimate(model, log, "difference")}  # the whole-log path
    for label, v in offline.items():
        np.testing.assert_allclose(errors[label], rms_after(v, truth, log.t), rtol=1e-3)
    assert np.all(errors["observer"] < 0.1 * errors["backward difference"])


def test_rovo_estimate_runs_on_the_example_log(tmp_path):
    out = tmp_path / "v.csv"
    res = CliRunner().invoke(app, ["estimate", str(LOG), "--model", "puma560-2dof", "--K", "20", "-o", str(out)])
    assert res.exit_code == 0, res.output
    t, v = read_velocities(out, 2)
    _, truth = read_velocities(TRUTH, 2)
    assert np.all(rms_after(v, truth, t) < 0.05)  # the simulated truth; the difference is 0.5 rad/s off
    np.testing.assert_array_equal(v, rovo.estimate(rovo.models.load("puma560-2dof"), LOG, "observer", K=20.0))
