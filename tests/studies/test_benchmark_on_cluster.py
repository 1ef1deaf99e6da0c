"""The estimator benchmark's tuning tasks on a Dask LocalCluster give the scores of a run in this process."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from rovo.cli import app

runner = CliRunner()


def _rows(done):
    """Every scenario's rows without their timings: what the tables rank."""
    out = {}
    for _, scenarios, _ in done:
        for sc in scenarios:
            for name, row in sc.rows.items():
                out[(sc.kind, sc.condition, name)] = (row.keywords, row.tuning_score, row.rms.tolist(), row.lag.tolist(),
                                                      {w: np.asarray(v).tolist() for w, v in row.windows.items()})
    return out


@pytest.mark.slow
def test_tasks_on_a_cluster_score_as_here():
    distributed = pytest.importorskip("distributed")
    pytest.importorskip("mujoco")
    pytest.importorskip("optuna")
    from rovo.studies.benchmark.protocol import StudyConfig, plan_arm, plan_tasks, run_tasks

    cfg = StudyConfig(arms=("puma560-2dof",), conditions=("exact",), rates=(250.0,), duration=3.0, n_trials=2,
                      noise_sweep_deg=(0.03,), error_sweep=(2.0,), sweep_trials=1, workers=1, real=())
    tasks = plan_tasks(cfg, 0, {"puma560-2dof": plan_arm("puma560-2dof", cfg, 0)})
    assert len(tasks) == 3
    here = run_tasks(tasks, 1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        seen = []
        there = run_tasks(tasks, 1, progress=seen.append, scheduler=c.scheduler_address)
    assert sorted(map(id, seen)) == sorted(map(id, tasks))
    assert [t for t, *_ in there] == tasks
    assert _rows(there) == _rows(here) and len(_rows(here)) > 3


def test_scheduler_refused_for_a_study_that_runs_here_only(one_line_error):
    res = runner.invoke(app, ["run", "fair-comparison", "--scheduler", "tcp://127.0.0.1:8786", "--json"])
    one_line_error(res, "--scheduler", "fair-comparison", "estimators")


def test_a_main_task_is_one_arm_rate_and_condition():
    from rovo.studies.benchmark.protocol import FULL, ArmPlan, plan_tasks

    plans = {a: ArmPlan(a, ("difference",), {}, {"difference": 1.0}) for a in FULL.arms}
    plans.update({c.key: ArmPlan(c.key, ("difference",), {}, {"difference": 1.0}) for c in FULL.real})
    main = [t for t in plan_tasks(FULL, 0, plans) if t.kind == "main"]
    cells = {(t.arm, t.rate, t.condition) for t in main}
    assert len(main) == len(cells) == len(FULL.arms) * len(FULL.rates) * len(FULL.conditions)
    assert all(t.scenarios == 1 for t in main)
