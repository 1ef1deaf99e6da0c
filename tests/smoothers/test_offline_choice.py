"""Criterion V and the truth-free choice of a smoother: unbiased against the band-limited truth, and rovo.estimate(offline=True)."""

from __future__ import annotations

import numpy as np
import pytest

import rovo
from rovo.logs import Log
from rovo.smoothers import get
from rovo.smoothers.criterion import Reference, bandlimit, linear_row_terms, nonlinear_divergence, risk
from rovo.smoothers.offline import estimate_offline
from rovo.studies.excitation import synthesize_logs

PUMA = rovo.models.load("puma560-2dof")
SIGMA = float(np.deg2rad(0.0818))


def smooth_motion(N=400, dt=0.004):
    t = np.arange(N) * dt
    q = np.stack([0.5 * np.sin(2 * np.pi * 1.3 * t) + 0.2 * np.sin(2 * np.pi * 3.1 * t + 1), 0.3 * np.cos(2 * np.pi * 2.2 * t)], 1)
    return t, q


def test_the_band_limit_is_found_between_the_motion_and_the_noise():
    t, q = smooth_motion(2000)
    y = q + SIGMA * np.random.default_rng(0).standard_normal(q.shape)
    band = bandlimit(t, y)
    assert np.all(band > 2.0) and np.all(band < 30.0), band


@pytest.mark.parametrize("name, keywords", [("butterworth", {"order": 4, "cutoff": 6.0}),
                                            ("kalman-ca-rts", {"q_c": 300.0, "sigma": SIGMA})])
def test_criterion_v_is_unbiased_for_the_error_against_the_band_limited_velocity(name, keywords):
    """Over 300 noise draws, the mean of R_V equals the mean squared error against v0 = D0 q (the exact expectation, not V's)."""
    t, q = smooth_motion()
    rng = np.random.default_rng(1)
    sm = get(name).build(n_dof=2, **keywords)
    reference = Reference(t, 15.0)
    rows = reference.rows
    Z, _, _ = reference.probes()
    V, A = sm.columns(t, Z, 0)
    cross_v, own_v, _, _ = linear_row_terms(V, A, reference)
    v0_true = reference.columns(q)[0]
    draws = q[None] + SIGMA * rng.standard_normal((300,) + q.shape)
    columns = draws.transpose(1, 0, 2).reshape(len(t), -1)  # every draw of both joints: one operator smooths them all
    v_all, v0_all = sm.columns(t, columns, 0)[0], reference.columns(columns)[0]
    R, mse = [], []
    for k in range(300):
        v, v0 = v_all[:, 2 * k:2 * k + 2], v0_all[:, 2 * k:2 * k + 2]
        R.append(risk(v, v0, rows, np.full(2, SIGMA), cross_v, own_v))
        mse.append(np.mean((v[rows] - v0_true[rows]) ** 2, axis=0))
    R, mse = np.array(R), np.array(mse)
    se = np.std(R - mse, axis=0) / np.sqrt(len(R))
    assert np.all(np.abs(R.mean(0) - mse.mean(0)) < 4 * se + 1e-12), (R.mean(0), mse.mean(0), se)


def test_the_monte_carlo_divergence_of_a_linear_smoother_is_its_exact_trace():
    """The probes' estimate for a nonlinear smoother, applied to a linear one, agrees with the exact row products within its noise."""
    t, q = smooth_motion(300)
    sm = get("butterworth").build(n_dof=2, order=4, cutoff=6.0)
    reference = Reference(t, 15.0)
    Z, _, _ = reference.probes()
    exact = linear_row_terms(*sm.columns(t, Z, 0), reference)
    cross_v, cross_a, _ = nonlinear_divergence(lambda Y, T: sm.smooth(t, Y), q, np.zeros_like(q), np.full(2, SIGMA),
                                               reference, probes=64)
    np.testing.assert_allclose(cross_v, exact[0], rtol=0.2)  # 64 probes: a few per cent of standard error
    np.testing.assert_allclose(cross_a, exact[2], rtol=0.2)


@pytest.fixture(scope="module")
def puma_log():
    (syn,) = synthesize_logs(PUMA, n_logs=1, duration=3.0, rate=250.0, sigma=SIGMA, seed=3)
    return syn


def test_auto_chooses_a_smoother_near_the_best_one_on_a_model_free_log(puma_log):
    """Model-free candidates on a simulated log: the chosen smoother's true error is within 1.3x of the best candidate's."""
    out = estimate_offline(None, puma_log.log, "auto")
    sel = out.selection
    rows = sel.reference.rows
    err = np.sqrt(np.mean((out.v[rows] - puma_log.v[rows]) ** 2, axis=0))
    best = np.min([np.sqrt(np.mean((s.v[rows] - puma_log.v[rows]) ** 2, axis=0)) for s in sel.scored], axis=0)
    assert np.all(err <= 1.3 * best), (err, best)
    assert out.a.shape == out.v.shape == puma_log.log.q.shape
    assert len(sel.explain()) == 2 and all(sel.describe(j) for j in range(2))


def test_rovo_estimate_offline(puma_log):
    log = puma_log.log
    out = rovo.estimate(PUMA, (log.t, log.q, log.tau), method="ekf-rts", offline=True, sigma_tau=0.05)
    rows = slice(25, -25)
    assert np.sqrt(np.mean((out.v[rows] - puma_log.v[rows]) ** 2)) < 0.003
    causal = rovo.estimate(PUMA, log, method="difference")
    assert causal.shape == log.q.shape
    with pytest.raises(ValueError, match="v0 applies to a causal estimate"):
        rovo.estimate(PUMA, log, method="butterworth", offline=True, v0=[0.0, 0.0])
    with pytest.raises(ValueError, match="an offline method must be auto or one of"):
        rovo.estimate(PUMA, log, method="observer", offline=True)
    with pytest.raises(ValueError, match="method auto chooses the parameters itself"):
        estimate_offline(PUMA, log, "auto", cutoff=3.0)
    with pytest.raises(ValueError, match="the log has 2 joints but the model has 3"):
        estimate_offline(rovo.models.load("puma560-3dof-planar"), log, "butterworth")
    with pytest.raises(ValueError, match="log must be a rovo.logs.Log"):
        estimate_offline(None, (log.t, log.q, log.tau), "butterworth")
    assert isinstance(log, Log)
