"""rovo._util.pool: the same outcomes, in the items' order, here, in processes and on a Dask LocalCluster."""

from __future__ import annotations

import math

import pytest

from rovo._util.pool import Outcome, run_all


def _root(x: float) -> float:
    if x < 0:
        raise ValueError(f"x must be >= 0, got {x}")
    return math.sqrt(x)


ITEMS = [4.0, 9.0, -1.0, 16.0]
EXPECTED = [Outcome(2.0), Outcome(3.0), Outcome(error="ValueError: x must be >= 0, got -1.0"), Outcome(4.0)]


def test_here_in_order_with_the_failure_captured():
    seen = []
    assert run_all(_root, ITEMS, done=lambda k, o: seen.append(k)) == EXPECTED
    assert seen == [0, 1, 2, 3]


def test_without_capture_the_error_is_raised():
    with pytest.raises(ValueError, match="x must be >= 0"):
        run_all(_root, ITEMS, capture=False)


def test_on_a_local_cluster_the_same_outcomes():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        seen = []
        assert run_all(_root, ITEMS, scheduler=c.scheduler_address, done=lambda k, o: seen.append(k)) == EXPECTED
        assert sorted(seen) == [0, 1, 2, 3]


@pytest.mark.slow
def test_in_processes_the_same_outcomes():
    assert run_all(_root, ITEMS, jobs=2) == EXPECTED
