"""Fixtures shared by the command-line tests."""

from __future__ import annotations

import pytest

import rovo.experiments
import rovo.tuning


@pytest.fixture
def one_line_error():
    """``check(result, *words)``: a CliRunner result ended with exit code 2 and one ``error:`` line holding ``words``."""

    def check(res, *words):
        assert res.exit_code == 2, res.output
        assert res.stderr.startswith("error: ") and res.stderr.count("\n") == 1, res.stderr
        for w in words:
            assert w in res.stderr, res.stderr

    return check


@pytest.fixture
def must_not_run(monkeypatch):
    """Make the work of ``rovo run tracking`` and ``rovo tune`` fail the test if it starts."""

    def work(*args, **kwargs):
        pytest.fail("the command started its work before refusing its arguments")

    monkeypatch.setattr(rovo.experiments.get("tracking"), "run", work)
    monkeypatch.setattr(rovo.tuning, "tune", work)
