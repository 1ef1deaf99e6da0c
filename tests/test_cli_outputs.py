"""Command-line outputs: refused before any work where they would destroy data, written whole, --force."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from typer.testing import CliRunner

import rovo
from rovo._util.atomic import MARKER
from rovo.cli import app
from rovo.logs import Log, write_log

runner = CliRunner()


@pytest.fixture
def log(tmp_path):
    t = np.arange(200) * 0.004
    q = np.column_stack([0.5 * np.sin(t), 0.2 * t])
    tau = rovo.models.load("puma560-2dof").inverse_dynamics(q, np.gradient(q, t, axis=0), np.zeros_like(q))
    path = tmp_path / "log.csv"
    write_log(path, Log(t, q, tau))
    return path


def _estimate(log, out, *extra):
    return runner.invoke(app, ["estimate", str(log), "--model", "puma560-2dof", "--K", "20,20", "-o", str(out), *extra])


# --- estimate: the output is never the input -------------------------------------------


@pytest.mark.parametrize("how", ["same", "dotdot", "symlink", "hardlink"])
def test_estimate_refuses_to_overwrite_its_input(log, tmp_path, monkeypatch, how, one_line_error):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    out = {"same": "log.csv", "dotdot": "sub/../log.csv", "symlink": "link.csv", "hardlink": "hard.csv"}[how]
    if how == "symlink":
        os.symlink(log, out)
    if how == "hardlink":
        os.link(log, out)
    before = log.read_bytes()
    for extra in ([], ["--force"]):  # --force never makes an input an output
        one_line_error(_estimate("log.csv", out, *extra), "is the input file", "refusing to overwrite")
    assert log.read_bytes() == before


def test_estimate_refuses_an_output_in_a_missing_folder_before_reading(tmp_path, one_line_error):
    res = _estimate(tmp_path / "missing.csv", tmp_path / "nowhere" / "v.csv")
    one_line_error(res, "does not exist", "nowhere")  # the output is checked first, the log is not read


def test_a_read_only_output_needs_force_and_keeps_its_mode(log, tmp_path, one_line_error):
    out = tmp_path / "v.csv"
    out.write_text("old\n")
    os.chmod(out, 0o444)
    one_line_error(_estimate(log, out), "read-only", "--force")
    assert out.read_text() == "old\n"
    res = _estimate(log, out, "--force")
    assert res.exit_code == 0, res.output
    assert out.read_text().startswith("t,v1,v2\n") and out.stat().st_mode & 0o777 == 0o444


def test_a_symlink_output_needs_force_which_replaces_the_link_not_its_target(log, tmp_path, one_line_error):
    target = tmp_path / "precious.csv"
    target.write_text("precious\n")
    out = tmp_path / "v.csv"
    out.symlink_to(target)
    one_line_error(_estimate(log, out), "symbolic link", "--force")
    res = _estimate(log, out, "--force")
    assert res.exit_code == 0, res.output
    assert not out.is_symlink() and out.read_text().startswith("t,v1,v2\n")
    assert target.read_text() == "precious\n"


def test_estimate_leaves_no_temporary(log, tmp_path):
    assert _estimate(log, tmp_path / "v.csv").exit_code == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv", "v.csv"]


# --- folders: refused before the work -----------------------------------------------------


@pytest.mark.parametrize("command", [["run", "tracking"], ["tune", "tracking", "--method", "observer"]])
def test_run_and_tune_refuse_a_file_as_out_before_working(tmp_path, must_not_run, command, one_line_error):
    out = tmp_path / "results.csv"
    out.write_text("a file\n")
    one_line_error(runner.invoke(app, [*command, "--out", str(out)]), "not a directory")
    assert out.read_text() == "a file\n"


def test_run_refuses_a_folder_it_did_not_write(tmp_path, must_not_run, one_line_error):
    (tmp_path / "notes.txt").write_text("mine")
    one_line_error(runner.invoke(app, ["run", "tracking", "--out", str(tmp_path)]), "did not write", MARKER)
    assert (tmp_path / "notes.txt").read_text() == "mine"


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
