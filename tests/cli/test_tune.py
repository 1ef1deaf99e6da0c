"""``rovo tune``: its storage checked before the work (nothing left behind), a tuning folder continues its study."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

import rovo
import rovo.tuning
from rovo.studies import get_problem
from rovo.cli import app
from rovo.tuning.storage import check_storage

runner = CliRunner()


@pytest.mark.parametrize(
    "storage, words",
    [
        ("sqlite:////nonexistent/dir/x.db", "folder '/nonexistent/dir' of the SQLite database does not exist"),
        ("bogus://x", "'bogus' is not a database"),
        ("just-a-file.db", "must be a database URL"),
    ],
)
@pytest.mark.parametrize("out", [None, "tuned"])
def test_a_bad_storage_is_refused_and_leaves_no_folder(tmp_path, monkeypatch, must_not_run, one_line_error,
                                                       storage, words, out):
    pytest.importorskip("sqlalchemy")
    monkeypatch.chdir(tmp_path)
    args = ["tune", "tracking", "--method", "observer", "--storage", storage] + (["--out", out] if out else [])
    one_line_error(runner.invoke(app, args), words)
    assert list(tmp_path.iterdir()) == []  # neither runs/ nor the --out folder nor a temporary


def test_a_storage_inside_the_out_folder_is_refused(tmp_path, must_not_run, one_line_error):
    pytest.importorskip("sqlalchemy")
    out = tmp_path / "tuned"
    out.mkdir()
    res = runner.invoke(app, ["tune", "tracking", "--method", "observer", "--out", str(out),
                              "--storage", f"sqlite:///{out / 'study.db'}"])
    one_line_error(res, "contains the input file")


def test_a_database_without_its_driver_is_named(tmp_path, rovo_cli, cli_error):
    pytest.importorskip("optuna")
    cli_error(rovo_cli("tune", "tracking", "--method", "observer", "--storage", "postgresql://u@localhost:1/db",
                       "--out", tmp_path / "t"), "storage: the postgresql driver", "is not installed", "pip install")


def test_the_library_checks_the_storage_too():
    pytest.importorskip("optuna")
    problem = get_problem("pd-step", "filtered-pd")
    with pytest.raises(ValueError, match="must be a database URL"):
        rovo.tuning.tune(problem, n_trials=1, seeds=[0], storage="just-a-file.db", study_name="s")
    assert check_storage(None) is None and check_storage("sqlite://") is None
    assert str(check_storage("sqlite:///study.db")) == "study.db"


def test_a_tuning_folder_given_again_continues_its_study(tmp_path):
    pytest.importorskip("optuna")
    out = tmp_path / "tuned"
    args = ["tune", "pd-step", "--method", "filtered-pd", "--n-trials", "1", "--seeds", "1", "--out", str(out), "--json"]
    trials = []
    for _ in range(2):
        res = runner.invoke(app, args)
        assert res.exit_code == 0, res.output
        trials.append(json.loads(res.stdout)["n_trials"])
    assert trials == [1, 2]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tuned"]
