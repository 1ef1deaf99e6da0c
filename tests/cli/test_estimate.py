"""``rovo estimate``: velocities written, bad input as one line with exit code 2, outputs never the input."""

from __future__ import annotations

import os

import numpy as np
import pytest

import rovo
from typer.testing import CliRunner

from rovo.cli import app
from rovo.logs import Log, write_log

runner = CliRunner()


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


def test_help_keeps_brackets_literal():
    res = runner.invoke(app, ["estimate", "--help"])
    assert res.exit_code == 0 and "rovo[urdf]" in res.stdout


# --- bad input: one line, exit code 2, no output ------------------------------------------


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


def test_estimate_error_names_the_option(tmp_path):
    log = tmp_path / "log.csv"
    log.write_text("t,q1,q2,tau1,tau2\n0,0,0,0,0\n0.004,0,0,0,0\n0.008,0,0,0,0\n")
    res = runner.invoke(app, ["estimate", str(log), "--model", "puma560-2dof", "--method", "filtered-difference",
                              "--Kf", "0,1", "-o", str(tmp_path / "v.csv")])
    assert res.exit_code == 2 and res.stderr.startswith("error: --Kf must be positive")


def test_a_parameter_given_twice_names_both(tmp_path, rovo_cli, cli_error):
    cli_error(rovo_cli("estimate", tmp_path / "any.csv", "--model", "puma560-2dof", "--param", "K=20", "--param", "K=30",
                       "-o", tmp_path / "v.csv"), "K is given twice, as --param K=20 and as --param K=30")
    cli_error(rovo_cli("estimate", tmp_path / "any.csv", "--model", "puma560-2dof", "--param", "K=20", "--K", "30",
                       "-o", tmp_path / "v.csv"), "as --param K=20 and as --K 30")


def test_damping_beyond_any_arm_is_named(tmp_path, rovo_cli, cli_error):
    pytest.importorskip("pinocchio")
    urdf = rovo.models.urdf_path("puma560-2dof")
    cli_error(rovo_cli("estimate", tmp_path / "any.csv", "--urdf", urdf, "--damping", "1e308", "--K", "10", "-o",
                       tmp_path / "v.csv"), "--damping must be >= 0 and at most 1e+06")


def test_urdf_arm_without_armature_warns(tmp_path):
    pytest.importorskip("pinocchio")
    from rovo.models.urdf import example_robot

    log = tmp_path / "log.csv"
    log.write_text("t,q1,q2,tau1,tau2\n" + "".join(f"{0.002 * i},0,0,0,0\n" for i in range(50)))
    urdf = str(example_robot("double-pendulum"))
    # a model-based method (the armature matters to it) on a log too short to tell motor- from link-side torque
    base = ["estimate", str(log), "--urdf", urdf, "--method", "observer", "--K", "20", "-o", str(tmp_path / "v.csv")]
    without = runner.invoke(app, base)
    assert without.exit_code == 0, without.output
    assert without.stderr.startswith("warning: no --armature")
    with_armature = runner.invoke(app, [*base, "--armature", "0.01"])
    assert with_armature.exit_code == 0 and "warning" not in with_armature.stderr


# --- the output is never the input ----------------------------------------------------------


def _estimate(log, out, *extra):
    return runner.invoke(app, ["estimate", str(log), "--model", "puma560-2dof", "--K", "20,20", "-o", str(out), *extra])


@pytest.mark.parametrize("how", ["same", "dotdot", "symlink", "hardlink"])
def test_estimate_refuses_to_overwrite_its_input(log_file, tmp_path, monkeypatch, how, one_line_error):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    out = {"same": "log.csv", "dotdot": "sub/../log.csv", "symlink": "link.csv", "hardlink": "hard.csv"}[how]
    if how == "symlink":
        os.symlink(log_file, out)
    if how == "hardlink":
        os.link(log_file, out)
    before = log_file.read_bytes()
    for extra in ([], ["--force"]):  # --force never makes an input an output
        one_line_error(_estimate("log.csv", out, *extra), "is the input file", "refusing to overwrite")
    assert log_file.read_bytes() == before


def test_estimate_refuses_an_output_in_a_missing_folder_before_reading(tmp_path, one_line_error):
    res = _estimate(tmp_path / "missing.csv", tmp_path / "nowhere" / "v.csv")
    one_line_error(res, "does not exist", "nowhere")  # the output is checked first, the log is not read


def test_a_read_only_output_needs_force_and_keeps_its_mode(log_file, tmp_path, one_line_error):
    out = tmp_path / "v.csv"
    out.write_text("old\n")
    os.chmod(out, 0o444)
    one_line_error(_estimate(log_file, out), "read-only", "--force")
    assert out.read_text() == "old\n"
    res = _estimate(log_file, out, "--force")
    assert res.exit_code == 0, res.output
    assert out.read_text().startswith("t,v1,v2\n") and out.stat().st_mode & 0o777 == 0o444


def test_a_symlink_output_needs_force_which_replaces_the_link_not_its_target(log_file, tmp_path, one_line_error):
    target = tmp_path / "precious.csv"
    target.write_text("precious\n")
    out = tmp_path / "v.csv"
    out.symlink_to(target)
    one_line_error(_estimate(log_file, out), "symbolic link", "--force")
    res = _estimate(log_file, out, "--force")
    assert res.exit_code == 0, res.output
    assert not out.is_symlink() and out.read_text().startswith("t,v1,v2\n")
    assert target.read_text() == "precious\n"


def test_estimate_leaves_no_temporary(log_file, tmp_path):
    assert _estimate(log_file, tmp_path / "v.csv").exit_code == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv", "v.csv"]
