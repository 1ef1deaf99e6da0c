"""``rovo list`` and ``rovo run``: the studies listed, JSON and run folders, progress lines when piped, --quiet,
--seeds, --jobs (processes give the serial results), options refused before the work."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time

import numpy as np
import pytest
from typer.testing import CliRunner

from rovo._util.atomic import MARKER
from rovo.cli import app, parse_seeds
from rovo.studies import REGISTRY
from rovo.studies.thesis import servo
from support import ROOT

runner = CliRunner()
SRC = str(ROOT / "src")


def piped_rovo(*args, env=None) -> subprocess.CompletedProcess:
    """``python -m rovo ARGS`` with stdout and stderr captured (so stderr is not a terminal)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")]), **(env or {})}
    return subprocess.run([sys.executable, "-m", "rovo", *args], capture_output=True, text=True, env=env, timeout=600)


# --- rovo list -------------------------------------------------------------------------------


def test_list_names_every_experiment():
    res = runner.invoke(app, ["list"])
    assert res.exit_code == 0
    for name in ("pd-step", "tracking", "step-size", "hardware-gains"):
        assert name in res.output


def test_list_is_a_table_with_aligned_columns():
    res = runner.invoke(app, ["list"])
    assert res.exit_code == 0
    rows = [line for line in res.stdout.splitlines() if line.strip().split(" ")[0] in REGISTRY]
    assert len(rows) == len(REGISTRY)
    starts = {line.index(study.title) for line, study in zip(rows, REGISTRY.values())}
    assert len(starts) == 1  # every title starts in the same column


# --- rovo run: what it prints and writes -------------------------------------------------------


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


def test_piped_run_prints_plain_status_lines(tmp_path):
    res = piped_rovo("run", "servo", "--out", str(tmp_path / "run"), env={"ROVO_HEARTBEAT_S": "0.2"})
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
    res = piped_rovo("run", "servo", "--out", str(tmp_path / "run"), "--quiet", env={"ROVO_HEARTBEAT_S": "0.2"})
    assert res.returncode == 0 and res.stderr == ""
    assert (tmp_path / "run" / "report.html").is_file()


# --- rovo run: seeds -----------------------------------------------------------------------------


@pytest.mark.parametrize("text, seeds", [("3", [3]), ("0-3", [0, 1, 2, 3]), ("0,5,2-3", [0, 5, 2, 3]), ("1-2,2", [1, 2])])
def test_parse_seeds(text, seeds):
    assert parse_seeds(text) == seeds


def test_seeds_give_medians_over_the_seeds():
    res = runner.invoke(app, ["run", "servo", "--seeds", "0-2", "--json", "--quiet"])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert payload["experiment"] == "servo" and payload["seeds"] == [0, 1, 2]
    single = servo.run([0, 1, 2])
    expected = np.median(single.metrics["reduced-order-noisy"]["vel_est_rms_deg_s"], axis=0)
    np.testing.assert_allclose(payload["methods"]["reduced-order-noisy"]["vel_est_rms_deg_s"], expected)


# --- rovo run: refused before the work -----------------------------------------------------------


def test_unknown_experiment_is_a_one_line_error():
    res = runner.invoke(app, ["run", "nope"])
    assert res.exit_code == 2
    assert "experiment must be one of" in res.stderr and res.stderr.count("\n") == 1


@pytest.mark.parametrize("args, words", [
    (["--seeds", "a-b"], "--seeds must be seeds and ranges"),
    (["--seeds", "5-2"], "a range must go up"),
    (["--seeds", "0-2", "--seed", "1"], "not both"),
    (["--jobs", "0"], "--jobs must be >= 1"),
])
def test_bad_run_options_are_one_line_errors(args, words):
    res = runner.invoke(app, ["run", "servo", *args, "--json"])
    assert res.exit_code == 2 and words in res.stderr and res.stderr.count("\n") == 1


def test_an_absurd_seed_range_is_refused_at_once(rovo_cli, cli_error):
    started = time.monotonic()
    cli_error(rovo_cli("run", "servo", "--seeds", "0-999999999999"), "--seeds names 1,000,000,000,000 seeds")
    assert time.monotonic() - started < 60  # it was killed for its memory


def test_run_refuses_a_folder_it_did_not_write(tmp_path, must_not_run, one_line_error):
    (tmp_path / "notes.txt").write_text("mine")
    one_line_error(runner.invoke(app, ["run", "tracking", "--out", str(tmp_path)]), "did not write", MARKER)
    assert (tmp_path / "notes.txt").read_text() == "mine"
