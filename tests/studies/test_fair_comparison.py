"""The fair comparison's tuning: the study's own runs are the scored ones, and worker processes change nothing."""

from __future__ import annotations

import numpy as np
import pytest

from rovo.studies import fair_comparison


@pytest.mark.slow
def test_fair_comparison_reuses_the_studys_runs_and_does_not_depend_on_the_processes():
    """The thesis's gains are the study's first trial and the tuned ones its best: the same runs as a fresh evaluation,
    and tuning in worker processes gives what tuning in this one does."""
    from rovo.studies import get_problem
    from rovo.tuning.study import evaluate

    work = [("pd-step", "observer-pd", 2, [0], 0), ("pd-step", "filtered-pd", 2, [0], 0)]
    here = fair_comparison._tune_all(work, 1, lambda fraction, detail="": None)
    pooled = fair_comparison._tune_all(work, 2, lambda fraction, detail="": None)
    for (experiment, method, _, seeds, _), a, b in zip(work, here, pooled):
        problem = get_problem(experiment, method)
        assert a["thesis"][0] == problem.thesis_gains
        for label in ("thesis", "tuned"):
            gains, ev = a[label]
            fresh = evaluate(problem, gains, seeds)
            assert ev.objective == fresh.objective and np.array_equal(ev.chatter_nm, fresh.chatter_nm)
            assert np.array_equal(ev.trace.tau, fresh.trace.tau)
            assert b[label][0] == gains and b[label][1].objective == ev.objective
