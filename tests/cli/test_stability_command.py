"""``rovo stability``: --gamma, one value per unknown parameter and only where a theorem adapts."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from rovo.cli import app
from rovo.studies.region import analyse

runner = CliRunner()
STABILITY = ["stability", "--model", "puma560-2dof-payload", "--K", "100,100", "--vmax", "2"]


def test_gamma_needs_one_value_per_unknown_parameter(one_line_error):
    one_line_error(runner.invoke(app, [*STABILITY, "--theorem", "4", "--gamma", "1,2,3"]),
                    "gamma must have 1 value", "a9", "got 3")
    with pytest.raises(ValueError, match="one per unknown parameter"):
        analyse("puma560-2dof-payload", 4, [100, 100], vmax=2.0, gamma=[1.0, 2.0])
    res = runner.invoke(app, [*STABILITY, "--theorem", "4", "--gamma", "3", "--json"])
    assert res.exit_code == 0 and json.loads(res.stdout)["gamma"] == [3.0]


def test_gamma_is_refused_where_no_theorem_adapts(one_line_error):
    one_line_error(runner.invoke(app, [*STABILITY, "--theorem", "1", "--gamma", "5"]), "--gamma applies to theorems 4 and 5")
