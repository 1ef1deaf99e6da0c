"""``rovo estimate --offline``: a smoother's velocity and acceleration columns, the truth-free choice, one-line errors."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

import rovo
from rovo.cli import app
from rovo.logs.csv import write_log
from rovo.smoothers import get
from rovo.studies.excitation import synthesize_logs

PUMA = rovo.models.load("puma560-2dof")


@pytest.fixture(scope="module")
def logfile(tmp_path_factory):
    (syn,) = synthesize_logs(PUMA, n_logs=1, duration=2.0, rate=250.0, sigma=float(np.deg2rad(0.0818)), seed=1)
    path = tmp_path_factory.mktemp("offline") / "run.csv"
    write_log(path, syn.log)
    return path, syn


def read(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1)


def test_a_named_smoother_writes_velocity_and_acceleration(logfile, tmp_path):
    path, syn = logfile
    out = tmp_path / "v.csv"
    result = CliRunner().invoke(app, ["estimate", str(path), "--offline", "--method", "kalman-ca-rts",
                                      "--param", "q_c=300", "-o", str(out)])
    assert result.exit_code == 0, result.output
    header, data = read(out)
    assert header == ["t", "v1", "v2", "a1", "a2"]
    expected = get("kalman-ca-rts").build(n_dof=2, q_c=300).smooth(syn.log.t, syn.log.q)
    np.testing.assert_allclose(data[:, 1:3], expected.v, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(data[:, 3:5], expected.a, rtol=1e-12, atol=1e-9)


def test_auto_with_a_model_reports_its_choice_per_joint(logfile, tmp_path):
    path, syn = logfile
    out = tmp_path / "v.csv"
    result = CliRunner().invoke(app, ["estimate", str(path), "--offline", "--model", "puma560-2dof", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "joint 1:" in result.output and "joint 2:" in result.output
    _, data = read(out)
    inner = slice(50, -50)
    assert np.sqrt(np.mean((data[inner, 1:3] - syn.v[inner]) ** 2)) < 0.02  # rad/s


@pytest.mark.parametrize("args, message", [
    (["--method", "nope"], "--method with --offline must be auto or one of butterworth"),
    (["--method", "ekf-rts"], "--method ekf-rts needs a model of the arm"),
    (["--method", "butterworth", "--param", "K=3"], "method 'butterworth' does not use K"),
    (["--param", "cutoff=3"], "--offline --method auto chooses the parameters itself"),
    (["--method", "butterworth", "--explain"], "--explain applies only with --method auto"),
])
def test_bad_options_are_one_line_errors(logfile, tmp_path, args, message):
    path, _ = logfile
    result = CliRunner().invoke(app, ["estimate", str(path), "--offline", "-o", str(tmp_path / "x.csv"), *args])
    assert result.exit_code == 2
    assert message in result.output
    assert "Traceback" not in result.output


def test_list_methods_lists_the_smoothers():
    result = CliRunner().invoke(app, ["estimate", "--offline", "--list-methods"])
    assert result.exit_code == 0
    for name in ("auto", "butterworth", "local-polynomial", "kalman-ca-rts", "ekf-rts", "ekf-disturbance-rts"):
        assert name in result.output
