"""The benchmark's real condition: the TX40 log, tuned on its first half against the reference, scored on the second."""

from dataclasses import replace

import numpy as np
import pytest

from rovo.datasets.cases import SPLIT_S
from rovo.logs.torque_residual import POOR_FIT, poorly_explained_joints
from rovo.studies.benchmark.protocol import QUICK, ArmPlan, Task, plan_tasks, run_task
from rovo.studies.benchmark.real import REAL_MODELS, RealCase, real_logs, real_model
from rovo.studies.benchmark.tables import real_findings, real_table

CASE = RealCase("staubli-tx40", 250.0, "noise", seed=0)


def test_the_halves_split_at_the_declared_time_and_carry_the_reference():
    tune, test = real_logs(CASE)
    assert tune.log.t[-1] < SPLIT_S <= test.log.t[0]
    assert tune.v_true.shape == tune.log.q.shape and test.v_true.shape == test.log.q.shape
    # the reference is the derivative of the positions: integrated over the second half it gives their change
    # (up to the added noise, sigma = 0.0818 deg = 1.4e-3 rad, and the trapezoid's error)
    travel = np.trapezoid(test.v_true, test.log.t, axis=0)
    np.testing.assert_allclose(travel, test.log.q[-1] - test.log.q[0], atol=0.01)


def test_the_identified_model_explains_the_held_out_torque_the_nominal_one_misses():
    _, test = real_logs(CASE)
    nominal = poorly_explained_joints(real_model(CASE.dataset, "nominal"), test.log)
    identified = poorly_explained_joints(real_model(CASE.dataset, "identified"), test.log)
    assert 0 in nominal and nominal[0] > 0.5  # the URDF alone: joint 1 misses most of its torque (friction, rotors)
    assert set(identified) <= {4, 5} and set(identified) < set(nominal)  # the wrist, whose torque is mostly friction
    assert POOR_FIT == 0.25


@pytest.fixture(scope="module")
def scenarios():
    """The real task as the benchmark runs it (:func:`run_task`), two methods, four trials."""
    config = replace(QUICK, n_trials=4, real=(CASE,))
    plan = ArmPlan(CASE.dataset, ("kalman-ca", "ekf-disturbance"), {"levant": "left out here"}, {})
    task = Task("real", CASE.dataset, CASE.rate, config, 0, plan, case=CASE)
    assert task in plan_tasks(config, 0, {"puma560-2dof": plan, CASE.key: plan})
    return run_task(task)[0]


def test_one_scenario_per_model_and_model_free_rows_shared(scenarios):
    assert [sc.condition for sc in scenarios] == [f"real-{m}" for m in REAL_MODELS]
    assert scenarios[0].rows["kalman-ca"] is scenarios[1].rows["kalman-ca"]
    for sc in scenarios:
        assert all(np.all(np.isfinite(row.rms)) for row in sc.rows.values())


def test_the_identified_model_makes_the_model_based_estimate_better(scenarios):
    nominal, identified = (sc.rows["ekf-disturbance"].median_rms for sc in scenarios)
    assert identified < 0.7 * nominal


def test_the_real_table_and_finding_report_the_scores(scenarios):
    real = {(sc.arm, sc.condition, sc.rate): sc for sc in scenarios}
    table = real_table(real)
    assert len(table.header) == 1 + 2 * len(REAL_MODELS) and [r[0] for r in table.rows] == ["kalman-ca", "ekf-disturbance"]
    identified = scenarios[1].rows
    ratio = identified["ekf-disturbance"].median_rms / identified["kalman-ca"].median_rms
    findings = real_findings(real)
    assert len(findings) == 2 and findings[1].endswith(f"(ratio {ratio:.2f}).")
    assert all(sc.skipped == {"levant": "left out here"} for sc in scenarios)
