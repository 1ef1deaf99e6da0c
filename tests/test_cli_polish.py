"""The small things of the command line: --version, rovo models, rovo list, help text, messages in option terms."""

from __future__ import annotations

import re

import pytest
from typer.testing import CliRunner

import rovo
from rovo.cli import app, in_option_terms
from rovo.studies import REGISTRY
from rovo.models import CATALOGUE

runner = CliRunner()


def test_version():
    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0 and res.stdout == f"rovo {rovo.__version__}\n"


def test_models_lists_the_whole_catalogue_with_its_joints():
    res = runner.invoke(app, ["models"])
    assert res.exit_code == 0, res.output
    for name, robot in CATALOGUE.items():
        n = robot.model().n_dof
        assert re.search(rf"^\s*{re.escape(name)}\s+{n}\s+(analytic|URDF)\s", res.stdout, re.M), name
    assert "rovo[urdf]" in res.stdout  # brackets are not read as markup


def test_list_is_a_table_with_aligned_columns():
    res = runner.invoke(app, ["list"])
    assert res.exit_code == 0
    rows = [line for line in res.stdout.splitlines() if line.strip().split(" ")[0] in REGISTRY]
    assert len(rows) == len(REGISTRY)
    starts = {line.index(study.title) for line, study in zip(rows, REGISTRY.values())}
    assert len(starts) == 1  # every title starts in the same column


def test_help_keeps_brackets_literal():
    res = runner.invoke(app, ["estimate", "--help"])
    assert res.exit_code == 0 and "rovo[urdf]" in res.stdout


@pytest.mark.parametrize("message, expected", [
    ("K_f must be positive on every joint", "--Kf must be positive on every joint"),
    ("method 'filtered-difference' needs K_f", "--method filtered-difference needs --Kf"),
    ("use a smaller gain or discretisation='zoh'", "use a smaller gain or --discretisation zoh"),
    ("K * dt < 2; K_fx and OK stay", "--K * dt < 2; K_fx and OK stay"),
])
def test_messages_in_option_terms(message, expected):
    options = {"K": "--K", "K_f": "--Kf", "method": "--method", "discretisation": "--discretisation"}
    assert in_option_terms(message, options) == expected


def test_estimate_error_names_the_option(tmp_path):
    log = tmp_path / "log.csv"
    log.write_text("t,q1,q2,tau1,tau2\n0,0,0,0,0\n0.004,0,0,0,0\n0.008,0,0,0,0\n")
    res = runner.invoke(app, ["estimate", str(log), "--model", "puma560-2dof", "--method", "filtered-difference",
                              "--Kf", "0,1", "-o", str(tmp_path / "v.csv")])
    assert res.exit_code == 2 and res.stderr.startswith("error: --Kf must be positive")


def test_urdf_arm_without_armature_warns(tmp_path):
    pytest.importorskip("pinocchio")
    from rovo.models.urdf import example_robot

    log = tmp_path / "log.csv"
    log.write_text("t,q1,q2,tau1,tau2\n" + "".join(f"{0.002 * i},0,0,0,0\n" for i in range(50)))
    urdf = str(example_robot("double-pendulum"))
    base = ["estimate", str(log), "--urdf", urdf, "--method", "difference", "-o", str(tmp_path / "v.csv")]
    without = runner.invoke(app, base)
    assert without.exit_code == 0, without.output
    assert without.stderr.startswith("warning: no --armature")
    with_armature = runner.invoke(app, [*base, "--armature", "0.01"])
    assert with_armature.exit_code == 0 and "warning" not in with_armature.stderr
