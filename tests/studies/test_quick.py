"""run(quick=True): the slow studies run smaller (their simulations and tuning stubbed, so these take no time)."""

from __future__ import annotations

import numpy as np
import pytest

from rovo.studies import fair_comparison


@pytest.mark.parametrize("quick", [False, True])
def test_fair_comparison_plan(quick, monkeypatch):
    """The quick plan tunes only the fast experiments, with fewer trials (the tuning itself is stubbed)."""
    calls = []

    def fake_evaluation(problem):
        return type("E", (), {"trace": None, "objective": 0.5, "diverged": 0, "chatter_nm": np.zeros(len(problem.tau_max)),
                              "feasible": lambda self, limit: True})()

    def fake_tune(problem, *, n_trials, seeds, evaluations, **kwargs):
        calls.append((problem.experiment, n_trials, len(seeds)))
        evaluations[0] = (problem.thesis_gains, fake_evaluation(problem))  # the enqueued thesis gains, also the best
        return type("T", (), {"best_gains": problem.thesis_gains, "best_number": 0})()

    monkeypatch.setattr(fair_comparison, "tune", fake_tune)
    result = fair_comparison.run([0], quick=quick)
    experiments = {e for e, _, _ in calls}
    if quick:
        assert experiments == set(fair_comparison.QUICK_EXPERIMENTS)
        assert {(n, s) for _, n, s in calls} == {(fair_comparison.QUICK_TRIALS, fair_comparison.QUICK_SEEDS)}
        assert result.findings[-1].startswith("Quick run")
    else:
        assert experiments == set(fair_comparison.PLAN)
    assert len(result.metrics) == 2 * len(calls)  # the thesis's and the tuned gains of every method
