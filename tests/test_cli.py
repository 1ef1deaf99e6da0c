"""The command line: JSON output, run folders, and one-line errors with exit code 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

import rovo
from typer.testing import CliRunner

from rovo.cli import app
from rovo.logs import Log, write_log

runner = CliRunner()


def test_list_names_every_experiment():
    res = runner.invoke(app, ["list"])
    assert res.exit_code == 0
    for name in ("pd-step", "tracking", "step-size", "hardware-gains"):
        assert name in res.output


def test_run_json_prints_one_object():
    res = runner.invoke(app, ["run", "tracking", "--seed", "3", "--json"])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert payload["experiment"] == "tracking" and payload["seed"] == 3
    obs = payload["methods"]["observer"]["pos_err_mean_deg"]
    ct = payload["methods"]["computed-torque"]["pos_err_mean_deg"]
    assert max(obs) <= 0.05 and min(c / o for c, o in zip(ct, obs)) >= 10


def test_run_writes_report_folder(tmp_path):
    out = tmp_path / "run"
    res = runner.invoke(app, ["run", "pd-step", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "2 % settling (s)" in res.stdout and "observer-pd" in res.stdout  # the summary table
    for f in ("report.md", "report.html", "results.json", "pd-step/metrics.json", "pd-step/filtered-pd_trace.csv"):
        assert (out / f).is_file(), f
    pngs = sorted(p.name for p in (out / "pd-step").glob("*.png"))
    assert len(pngs) == 4
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 4  # self-contained
    assert json.loads((out / "results.json").read_text())[0]["experiment"] == "pd-step"


def test_unknown_experiment_is_a_one_line_error():
    res = runner.invoke(app, ["run", "nope"])
    assert res.exit_code == 2
    assert "experiment must be one of" in res.stderr and res.stderr.count("\n") == 1


@pytest.fixture
def log_file(tmp_path):
    t = np.arange(200) * 0.004
    q = np.column_stack([0.5 * np.sin(t), 0.2 * t])
    v = np.column_stack([0.5 * np.cos(t), np.full_like(t, 0.2)])
    a = np.column_stack([-0.5 * np.sin(t), np.zeros_like(t)])
    tau = rovo.models.load("puma560-2dof").inverse_dynamics(q, v, a)  # a consistent log
    path = tmp_path / "log.csv"
    write_log(path, Log(t, q, tau))
    return path


@pytest.mark.parametrize(
    "args",
    [
        ["--method", "observer", "--K", "20,20"],
        ["--method", "filtered-difference", "--Kf", "20,20"],
        ["--method", "difference"],
    ],
)
def test_estimate_writes_velocities(log_file, tmp_path, args):
    out = tmp_path / "v.csv"
    res = runner.invoke(app, ["estimate", str(log_file), "--model", "puma560-2dof", *args, "-o", str(out)])
    assert res.exit_code == 0, res.output
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (200, 3)
    assert open(out).readline().strip() == "t,v1,v2"
    # joint 2 moves at 0.2 rad/s: every method recovers it once started
    assert abs(np.median(data[50:, 2]) - 0.2) < 0.02


@pytest.mark.parametrize(
    "args, words",
    [
        (["--model", "puma560-2dof", "--method", "observer"], "--method observer needs --K"),
        (["--model", "servo", "--K", "2"], "wrong number of joints"),
        (["--model", "puma", "--K", "2,2"], "model must be one of"),
        (["--model", "puma560-2dof", "--K", "2,x"], "--K must be comma-separated numbers"),
        (["--model", "puma560-2dof", "--K", "-1,2"], "K must be positive"),
        (["--model", "puma560-2dof", "--method", "magic"], "method"),
    ],
)
def test_estimate_bad_input_exit_2_and_no_output(log_file, tmp_path, args, words):
    out = tmp_path / "v.csv"
    res = runner.invoke(app, ["estimate", str(log_file), *args, "-o", str(out)])
    assert res.exit_code == 2
    assert words in res.stderr and res.stderr.count("\n") == 1
    assert not out.exists()


def test_estimate_bad_log_exit_2(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q1,q2,tau1,tau2\n0,0,0,0,0\n0.004,nan,0,0,0\n")
    out = tmp_path / "v.csv"
    res = runner.invoke(app, ["estimate", str(bad), "--model", "puma560-2dof", "--K", "2,2", "-o", str(out)])
    assert res.exit_code == 2 and "non-finite" in res.stderr
    assert not out.exists()
