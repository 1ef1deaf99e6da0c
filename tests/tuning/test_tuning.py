"""Chatter-constrained gain tuning: bounds, the constraint, the study, and shared studies."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

optuna = pytest.importorskip("optuna")

from rovo.cli import app  # noqa: E402
from rovo.studies import STUDIES, get_problem  # noqa: E402
from rovo.tuning import evaluate, tune  # noqa: E402
from rovo.observers.base import explicit_cap  # noqa: E402
from rovo.tuning.problems import BOUND_FACTOR  # noqa: E402

runner = CliRunner()


def test_problems_cover_the_four_experiments_and_their_bounds():
    assert {s.name for s in STUDIES if s.tuning is not None} == {"tracking", "pd-step", "adaptive", "force"}
    p = get_problem("tracking", "observer")
    np.testing.assert_allclose(p.chatter_limit, 0.04 * np.array([156.0, 63.3]))
    b = p.bounds()
    assert b["K_p_1"] == pytest.approx((1000 / BOUND_FACTOR, 1000 * BOUND_FACTOR))
    assert b["K_1"] == pytest.approx((2.0 / BOUND_FACTOR, 2.0 * BOUND_FACTOR))
    # an explicit-update gain is capped where the estimator's own check lets it run (4 x 200 would be refused);
    # the controller's gains are not explicit
    fast = dataclasses.replace(p, thesis_gains={**p.thesis_gains, "K": (200.0, 200.0), "K_p": (200.0, 200.0)})
    hi = fast.bounds()["K_1"][1]
    assert hi == pytest.approx(explicit_cap(p.dt)) and fast.bounds()["K_p_1"][1] == pytest.approx(800.0)
    p.estimator("observer", {**p.thesis_gains, "K": (hi, hi)}).check_dt(p.dt)
    with pytest.raises(ValueError, match="K \\* dt must be < 1.5"):
        p.estimator("observer", {**p.thesis_gains, "K": (hi / 0.9, hi)}).check_dt(p.dt)
    params = {name: np.sqrt(lo * hi) for name, (lo, hi) in b.items()}
    gains = p.gains_from(params)
    assert gains["K_p"] == pytest.approx((1000.0, 300.0))  # geometric centre = thesis value
    with pytest.raises(ValueError, match="method must be one of"):
        get_problem("tracking", "magic")
    # the chatter limits come from the experiments' arms
    np.testing.assert_allclose(get_problem("force", "hogan").chatter_limit, 0.04 * np.array([156.0, 63.3, 15.0]))
    assert get_problem("adaptive", "observer").tau_max == (156.0, 63.3)


@pytest.mark.slow
def test_best_gains_keep_the_chatter_limit_on_every_seed():
    p = get_problem("tracking", "computed-torque")
    seeds = [0, 1]
    result = tune(p, n_trials=6, seeds=seeds, storage=None, study_name="t", sampler_seed=1)
    assert result.feasible
    for s in seeds:  # each seed on its own
        ev = evaluate(p, result.best_gains, [s])
        assert np.all(ev.chatter_nm <= p.chatter_limit + 1e-12)
    # the best value is the objective of the best gains
    assert evaluate(p, result.best_gains, seeds).objective == pytest.approx(result.best_value)


@pytest.mark.slow
def test_tuned_observer_beats_the_thesis_gains_on_tracking():
    p = get_problem("tracking", "observer")
    seeds = [0, 1, 2, 3]
    result = tune(p, n_trials=40, seeds=seeds, storage=None, study_name="t", sampler_seed=0)
    thesis = evaluate(p, p.thesis_gains, seeds)
    assert result.feasible
    assert result.best_value < thesis.objective


@pytest.mark.slow
def test_two_workers_share_one_study(tmp_path):
    storage = f"sqlite:///{tmp_path / 'shared.db'}"
    cmd = [sys.executable, "-m", "rovo", "tune", "pd-step", "--method", "filtered-pd", "--n-trials", "2",
           "--seeds", "1", "--storage", storage, "--study", "shared", "--json"]
    workers = [subprocess.Popen(cmd + ["--out", str(tmp_path / f"w{k}")], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
               for k in range(2)]
    outputs = [w.communicate(timeout=300) for w in workers]
    for w, (out, err) in zip(workers, outputs):
        assert w.returncode == 0, err.decode()
        assert json.loads(out)["study"] == "shared"
    study = optuna.load_study(study_name="shared", storage=storage)
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    assert len(complete) == 4


def test_cli_json_and_errors(tmp_path):
    res = runner.invoke(app, ["tune", "pd-step", "--method", "observer-pd", "--n-trials", "2", "--seeds", "1",
                              "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert set(payload) >= {"best_params", "best_value", "chatter_nm", "n_trials"}
    assert (tmp_path / "best.json").is_file() and (tmp_path / "history.png").is_file() and (tmp_path / "tune.db").is_file()
    res = runner.invoke(app, ["tune", "nope", "--method", "x"])
    assert res.exit_code == 2 and "experiment must be one of" in res.stderr
    res = runner.invoke(app, ["tune", "tracking", "--method", "observer", "--n-trials", "0"])
    assert res.exit_code == 2 and "--n-trials" in res.stderr
