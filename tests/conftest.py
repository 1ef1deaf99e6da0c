"""Fixtures shared by the tests (helpers that are not fixtures live in the ``support`` package)."""

from __future__ import annotations

import dataclasses

import pytest

import rovo.studies
import rovo.tuning

pytest.register_assert_rewrite("support")  # before support is imported: its asserts explain themselves

from support.command import rovo_command  # noqa: E402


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

    monkeypatch.setitem(rovo.studies.REGISTRY, "tracking", dataclasses.replace(rovo.studies.get("tracking"), run=work))
    monkeypatch.setattr(rovo.tuning, "tune", work)


@pytest.fixture(scope="session")
def rovo_cli():
    """``rovo_cli(*args, cwd=None, timeout=300)``: run the real ``rovo`` entry point in a subprocess; a CompletedProcess (text)."""
    import subprocess

    command = rovo_command()

    def run(*args, cwd=None, timeout=300, stdin=None):
        return subprocess.run([*command, *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=timeout,
                              stdin=subprocess.DEVNULL if stdin is None else stdin)

    return run


@pytest.fixture
def cli_error():
    """``check(proc, *words)``: a subprocess of rovo ended with exit code 2 and one ``error:`` line holding ``words``."""

    def check(proc, *words):
        assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
        lines = [line for line in proc.stderr.splitlines() if not line.startswith("warning:")]
        assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
        assert "Traceback" not in proc.stderr
        for w in words:
            assert w in lines[0], lines[0]

    return check
