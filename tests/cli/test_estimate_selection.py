"""``rovo estimate --method auto --save-selection`` then ``--selection``: the same output, byte for byte; ``--json``; bad files."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

import rovo
from rovo.cli import app
from rovo.logs import write_log
from rovo.studies.excitation import synthesize_logs

runner = CliRunner()
AUTO = ["--model", "puma560-2dof", "--method", "auto", "--candidates", "kalman-ca,levant,observer", "--trials", "3"]


@pytest.fixture(scope="module")
def log_file(tmp_path_factory):
    (rec,) = synthesize_logs(rovo.models.load("puma560-2dof"), n_logs=1, duration=6.0, rate=250.0, seed=2)
    path = tmp_path_factory.mktemp("logs") / "run.csv"
    write_log(path, rec.log)
    return path


def test_a_kept_choice_writes_the_same_file_byte_for_byte(log_file, tmp_path):
    first, second, sel = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "sel.json"
    chose = runner.invoke(app, ["estimate", str(log_file), "-o", str(first), *AUTO, "--save-selection", str(sel)])
    assert chose.exit_code == 0, chose.output
    assert "auto: choosing" in chose.stderr  # progress on stderr, also when not a terminal
    kept = runner.invoke(app, ["estimate", str(log_file), "-o", str(second), "--model", "puma560-2dof", "--method", "auto",
                               "--selection", str(sel), "--json"])
    assert kept.exit_code == 0, kept.output
    assert first.read_bytes() == second.read_bytes()
    record = json.loads(kept.stdout)
    assert record["format"] == "rovo-selection" and record["output"] == str(second)
    assert [j["method"] for j in record["joints"]] == [j["method"] for j in json.loads(sel.read_text())["joints"]]


@pytest.mark.parametrize("text, words", [
    ("{}", "is not a rovo selection file"),
    ('{"format": "rovo-selection", "version": 1, "n_dof": 3, "joints": [{}, {}, {}]}', "lacks joint, method, parameters"),
])
def test_a_bad_selection_file_is_one_line_with_exit_code_2(log_file, tmp_path, text, words):
    sel = tmp_path / "sel.json"
    sel.write_text(text)
    result = runner.invoke(app, ["estimate", str(log_file), "-o", str(tmp_path / "v.csv"), "--model", "puma560-2dof",
                                 "--method", "auto", "--selection", str(sel)])
    assert result.exit_code == 2
    assert words in result.output and "Traceback" not in result.output
    assert not (tmp_path / "v.csv").exists()


def test_a_selection_of_three_joints_on_a_two_joint_log_is_refused(log_file, tmp_path):
    sel = tmp_path / "sel.json"
    assert runner.invoke(app, ["estimate", str(log_file), "-o", str(tmp_path / "a.csv"), *AUTO,
                               "--save-selection", str(sel)]).exit_code == 0
    record = json.loads(sel.read_text())
    record["n_dof"] = 3
    record["joints"].append(dict(record["joints"][0], joint=2))
    for j in record["joints"]:
        j["parameters"] = {k: (v + [v[0]] if isinstance(v, list) else v) for k, v in j["parameters"].items()}
    sel.write_text(json.dumps(record))
    result = runner.invoke(app, ["estimate", str(log_file), "-o", str(tmp_path / "v.csv"), "--model", "puma560-2dof",
                                 "--method", "auto", "--selection", str(sel)])
    assert result.exit_code == 2 and "the selection has 3 joints but the log has 2" in result.output
