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
from rovo.identification.synthesize import synthesize_logs
from rovo.logs import write_log
from rovo.logs_artefacts import add_logging_artefacts
from rovo.offline import estimate_velocities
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
