"""``rovo identify --velocities offline``: the offline smoother's derivatives, and the held-out error of both reported."""

from __future__ import annotations

import numpy as np
from typer.testing import CliRunner

import rovo
from rovo.cli import app
from rovo.logs.csv import write_log
from rovo.studies.excitation import synthesize_logs


def test_identify_with_offline_velocities_reports_both_held_out_errors(tmp_path):
    model = rovo.models.load("puma560-2dof")
    paths = []
    for k, syn in enumerate(synthesize_logs(model, n_logs=2, duration=6.0, rate=250.0, sigma=float(np.deg2rad(0.0818)), seed=2)):
        paths.append(tmp_path / f"run{k}.csv")
        write_log(paths[-1], syn.log)
    result = CliRunner().invoke(app, ["identify", str(paths[0]), "--model", "puma560-2dof", "--params", "base",
                                      "--holdout", str(paths[1]), "--velocities", "offline", "--out", str(tmp_path / "id"),
                                      "--quiet"])
    assert result.exit_code == 0, result.output
    assert "velocities filter: held-out RMS torque error" in result.output
    assert "velocities offline: held-out RMS torque error" in result.output
    assert (tmp_path / "id" / "model.json").exists()
    bad = CliRunner().invoke(app, ["identify", str(paths[0]), "--model", "puma560-2dof", "--params", "base",
                                   "--velocities", "fast", "--out", str(tmp_path / "x"), "--quiet"])
    assert bad.exit_code == 2 and "--velocities must be filter, offline or offline-refined" in bad.output
