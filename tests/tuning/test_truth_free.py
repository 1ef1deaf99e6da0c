"""Truth-free selection of the estimator per joint (rovo.select_estimator, rovo estimate --method auto).

A reduced version of the validation (benchmarks/bench_auto.py): the PUMA
2-DOF, short logs with logging artefacts, a few candidate methods and a
small trial budget. The margins were measured on these seeds.
"""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

import rovo
from rovo.cli import app
from rovo.studies.excitation import synthesize_logs
from rovo.logs import write_log
from rovo.logs.artefacts import add_logging_artefacts
from rovo.observers.whole_log import estimate_velocities
from rovo.tuning.estimators import rms_per_joint, tune_estimator
from rovo.tuning.truth_free import forward_reference

CANDIDATES = ["difference", "filtered-difference", "kalman-ca", "savitzky-golay", "observer", "ekf"]


@pytest.fixture(scope="module")
def case():
    model = rovo.models.load("puma560-2dof")
    recs = synthesize_logs(model, n_logs=3, duration=8.0, rate=250.0, seed=1)
    out = []
    for k, rec in enumerate(recs):
        a = add_logging_artefacts(rec.log, 100 + k)
        out.append((a.log, rec.v[a.ticks]))
    sel = rovo.select_estimator(model, out[0][0], methods=CANDIDATES, n_trials=8)
    return model, out, sel


def test_reference_error_is_what_it_claims(case):
    model, logs, sel = case
    log, v = logs[0]
    ref = sel.reference
    true_rms = np.sqrt(np.mean((ref.v[ref.rows] - v[ref.rows]) ** 2, axis=0))
    assert np.all(ref.error_rms < 2.0 * true_rms) and np.all(ref.error_rms > 0.5 * true_rms)
    # without the torque term the fit misses the motion the controller's noise drives
    plain = forward_reference(log, ref.sigma)
    plain_rms = np.sqrt(np.mean((plain.v[plain.rows] - v[plain.rows]) ** 2, axis=0))
    assert np.all(true_rms < plain_rms)


def test_a_wrong_model_does_not_spoil_the_reference(case):
    """A negative damping (as identification can return) makes the torque-driven motion grow without bound:
    the reference falls back, per joint, on the plain fit, which it finds better by its own error estimate."""
    model, logs, sel = case
    log, v = logs[0]
    ref = sel.reference
    wrong = model.with_theta(np.where(np.isin(model.param_names, ["f1", "f2"]), -30.0, model.theta))
    assert np.all(np.diag(np.atleast_2d(wrong.F)) < 0)
    bad = forward_reference(log, ref.sigma, model=wrong)
    plain = forward_reference(log, ref.sigma)
    np.testing.assert_allclose(bad.v[bad.rows], plain.v[plain.rows])
    assert np.all(np.isfinite(bad.error_rms)) and np.all(bad.error_rms == plain.error_rms)


def test_auto_beats_the_truth_tuned_filtered_difference(case):
    model, logs, sel = case
    (test_log, v_test), (tune_log, v_tune) = logs[1], logs[2]
    auto = rms_per_joint(sel.estimate(test_log), v_test, test_log.t)
    fd = tune_estimator("filtered-difference", model, [(tune_log, v_tune)], n_trials=15)
    fd_rms = rms_per_joint(estimate_velocities(model, test_log, "filtered-difference", **fd.keywords), v_test, test_log.t)
    diff = rms_per_joint(estimate_velocities(model, test_log, "difference"), v_test, test_log.t)
    assert np.median(auto) <= 0.6 * np.median(fd_rms)
    assert np.all(auto <= fd_rms) and np.all(auto <= 0.2 * diff)
    # its own error estimate is of the right size
    assert np.all(sel.rms <= sel.rms_bound) and np.all(sel.rms < 2.0 * auto) and np.all(sel.rms_bound > 0.9 * auto)
    print("auto", auto, "fd", fd_rms, "diff", diff, "est", sel.rms, "bound", sel.rms_bound)


def test_streaming_estimator_reproduces_the_offline_estimate(case):
    model, logs, sel = case
    log = logs[1][0]
    est = sel.streaming(float(np.median(np.diff(log.t))))
    v = [est.reset(log.q[0])]
    for i in range(1, 400):
        v.append(est.update(log.q[i], log.tau[i - 1], dt=float(log.t[i] - log.t[i - 1])))
    np.testing.assert_allclose(np.array(v), sel.estimate(log)[:400], rtol=1e-9, atol=1e-9)


def test_cli_auto_explain_prints_one_line_per_joint(case, tmp_path):
    model, logs, _ = case
    path = tmp_path / "run.csv"
    write_log(path, logs[0][0])
    out = tmp_path / "v.csv"
    res = CliRunner().invoke(app, ["estimate", str(path), "--model", "puma560-2dof", "--method", "auto", "--explain",
                                   "--trials", "3", "--candidates", "difference,filtered-difference,kalman-ca",
                                   "-o", str(out)])
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    assert sum(line.startswith(("q1:", "q2:")) for line in lines) == 2  # the choice per joint
    assert sum(line.strip().startswith(("q1:", "q2:")) and "kalman-ca" in line and "difference" in line
               for line in lines) >= 2  # the ranking per joint
    assert out.is_file() and len(out.read_text().splitlines()) == len(logs[0][0].t) + 1


def test_cli_auto_refuses_parameters(tmp_path):
    res = CliRunner().invoke(app, ["estimate", "x.csv", "--model", "puma560-2dof", "--method", "auto", "--Kf", "50",
                                   "-o", str(tmp_path / "v.csv")])
    assert res.exit_code == 2 and "chooses the parameters" in res.output


# --- what auto says about its own error: never 0, and an "at most" that holds ---------------------------------

BOUND_METHODS = ["difference", "filtered-difference", "kalman-ca", "ekf-disturbance", "observer-dob"]


def _true_rms(sel, log, v_true):
    rows = sel.reference.rows
    return np.sqrt(np.mean((sel.estimate(log)[rows] - v_true[rows]) ** 2, axis=0))


@pytest.mark.slow
@pytest.mark.parametrize("arm, condition", [(arm, c) for arm in ("puma560-2dof",)
                                            for c in ("exact", "model-error", "logging-artefacts", "quantised-12bit",
                                                      "quantised-16bit")]
                         + [("ur5", "exact"), ("ur5", "model-error")])
def test_the_at_most_bound_holds_on_every_joint_of_the_benchmarks_logs(arm, condition):
    pytest.importorskip("mujoco")
    from rovo.studies.benchmark.arms import get_arm
    from rovo.studies.benchmark.conditions import CONDITIONS
    from rovo.studies.benchmark.simulation import bench_log

    cond = CONDITIONS[condition]
    b = bench_log(arm, cond, 250.0, seed=7, duration=5.0)  # another seed than the one REFERENCE_ERROR_RANGE came from
    sel = rovo.select_estimator(get_arm(arm).model(), b.log, methods=BOUND_METHODS, n_trials=4)
    true = _true_rms(sel, b.log, b.v_true)
    assert np.all(sel.rms_bound >= true), (sel.rms_bound, true)
    for c in sel.choices:
        assert c.resolution > 0 and (c.resolved or "below what the log's reference resolves" in c.describe())
        assert " 0 mrad/s" not in c.describe() and "0.00" not in c.describe()


def test_a_very_noisy_log_says_its_error_cannot_be_resolved():
    rng = np.random.default_rng(0)
    t = np.arange(2500) * 0.004
    q = np.column_stack([np.sin(np.pi * t), 0.5 * np.cos(0.6 * np.pi * t)])
    v_true = np.column_stack([np.pi * np.cos(np.pi * t), -0.3 * np.pi * np.sin(0.6 * np.pi * t)])
    log = rovo.logs.Log(t, q + 0.5 * rng.standard_normal(q.shape), np.zeros_like(q))  # sigma = 0.5 rad
    sel = rovo.select_estimator(None, log, n_trials=4)
    assert np.all(sel.rms_bound >= _true_rms(sel, log, v_true))  # the true error is above 0.3 rad/s on every joint
    assert not any(c.resolved for c in sel.choices)
    assert all("below what the log's reference resolves" in c.describe() for c in sel.choices)


def test_a_noise_free_log_does_not_claim_a_resolution_it_lacks():
    """The exactly sampled servo, no noise: the reference's own error estimate would say 2e-7 of its velocity."""
    from scipy.linalg import expm

    servo = rovo.models.load("servo")
    m, b = 1.166, 4.54
    dt, t = 0.004, np.arange(2500) * 0.004
    u = m * 0.52 * np.pi**2 * np.cos(np.pi * t) + b * 0.52 * np.pi * np.sin(np.pi * t) + 2 * np.sin(7 * t)
    E = expm(np.array([[0, 1, 0], [0, -b / m, 1 / m], [0, 0, 0]]) * dt)  # zero-order hold of u, exact
    x = np.zeros((t.size, 2))
    for i in range(1, t.size):
        x[i] = (E @ np.array([x[i - 1, 0], x[i - 1, 1], u[i - 1]]))[:2]
    log = rovo.logs.Log(t, x[:, :1], u[:, None])
    sel = rovo.select_estimator(servo, log, methods=["kalman-ca", "observer", "ekf"], n_trials=4)
    assert np.all(sel.rms_bound >= _true_rms(sel, log, x[:, 1:]))
