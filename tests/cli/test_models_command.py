"""``rovo models``: the whole catalogue, each arm with its joints and kind."""

from __future__ import annotations

import re

from typer.testing import CliRunner

from rovo.cli import app
from rovo.models import CATALOGUE

runner = CliRunner()


def test_models_lists_the_whole_catalogue_with_its_joints():
    res = runner.invoke(app, ["models"])
    assert res.exit_code == 0, res.output
    for name, robot in CATALOGUE.items():
        n = robot.model().n_dof
        assert re.search(rf"^\s*{re.escape(name)}\s+{n}\s+(analytic|URDF)\s", res.stdout, re.M), name
    assert "rovo[urdf]" in res.stdout  # brackets are not read as markup
