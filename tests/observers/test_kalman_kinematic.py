"""Kinematic Kalman filters (kalman-cv, kalman-ca): checks independent of the implementation's own algebra."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from rovo.observers import REGISTRY
from rovo.observers.kalman_kinematic import (
    INITIAL_ACCELERATION_STD,
    INITIAL_VELOCITY_STD,
    KalmanCA,
    KalmanCV,
    process_noise,
)
from support.streams import jittered_times, run

DT = 0.004


def chain(order, dt):
    """F, G of a chain of ``order`` integrators driven by white noise in the last state, exactly by expm."""
    size = order + 1
    A = np.diag(np.ones(order), 1)
    G = np.zeros((size, 1))
    G[-1] = 1.0
    return A, G, scipy.linalg.expm(A * dt)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("dt", [1e-3, 0.004, 0.37])
def test_process_noise_is_van_loans_integral(order, dt):
    """Q per unit q_c from the closed form equals Van Loan's block exponential of the continuous model."""
    A, G, F = chain(order, dt)
    size = order + 1
    block = np.zeros((2 * size, 2 * size))
    block[:size, :size] = -A
    block[:size, size:] = G @ G.T
    block[size:, size:] = A.T
    E = scipy.linalg.expm(block * dt)
    Q = E[size:, size:].T @ E[:size, size:]
    np.testing.assert_allclose(process_noise(dt, order), Q, rtol=1e-10, atol=1e-16 * dt)
    if order == 2:
        expected = np.array([[dt**5 / 20, dt**4 / 8, dt**3 / 6], [dt**4 / 8, dt**3 / 3, dt**2 / 2],
                             [dt**3 / 6, dt**2 / 2, dt]])
        np.testing.assert_allclose(process_noise(dt, 2), expected, rtol=1e-14)


@pytest.mark.parametrize("cls,order", [(KalmanCV, 1), (KalmanCA, 2)])
def test_gain_converges_to_the_riccati_steady_state(cls, order):
    """With a constant period the gain and covariance converge to the discrete algebraic Riccati equation's."""
    q_c = np.array([0.5, 40.0, 3e3])
    sigma = np.array([1e-3, 2e-3, 5e-4])
    est = cls(3, q_c=q_c, sigma=sigma, quantum=[0.0, 1e-3, 0.0])
    rng = np.random.default_rng(3)
    n_steps = 4000
    t = np.arange(n_steps + 1) * DT
    q = 0.3 * np.sin(np.outer(t, [1.0, 2.0, 3.0])) + 1e-3 * rng.standard_normal((n_steps + 1, 3))
    states, _ = run(est, q, t)
    gain = est.gain(states[-1])
    _, _, F = chain(order, DT)
    H = np.zeros((1, order + 1))
    H[0, 0] = 1.0
    for j in range(3):
        R = sigma[j] ** 2 + (1e-3 if j == 1 else 0.0) ** 2 / 12
        X = scipy.linalg.solve_discrete_are(F.T, H.T, q_c[j] * process_noise(DT, order), np.array([[R]]))
        K = (X @ H.T / (H @ X @ H.T + R)).ravel()
        np.testing.assert_allclose(gain[j], K, rtol=1e-8)
        P = X - np.outer(X @ H.T, H @ X) / (H @ X @ H.T + R)
        np.testing.assert_allclose(states[-1].P[j], P, rtol=1e-8, atol=1e-14 * np.max(np.abs(P)))
    # and not by accident: early on, from the broad start, the gain is far from it
    assert not np.allclose(est.gain(states[3]), gain, rtol=1e-2)


@pytest.mark.parametrize("cls,order", [(KalmanCV, 1), (KalmanCA, 2)])
def test_equals_a_textbook_filter_on_jittered_periods(cls, order):
    """The vectorised filter equals a per-joint matrix Kalman filter (F, Q by expm and Van Loan) at variable periods."""
    q_c = [2.0, 300.0]
    est = cls(2, q_c=q_c, sigma=[1e-3, 4e-3], quantum=[2e-3, 0.0])
    t = jittered_times(600, DT, seed=1)
    rng = np.random.default_rng(2)
    q = np.stack((np.sin(t), np.cos(3 * t)), -1) + 2e-3 * rng.standard_normal((len(t), 2))
    v0 = np.array([0.5, -0.2])
    _, estimates = run(est, q, t, v0)
    size = order + 1
    for j in range(2):
        R = est.R[j]
        x = np.zeros(size)
        x[0], x[1] = q[0, j], v0[j]
        P = np.diag([R, INITIAL_VELOCITY_STD**2, INITIAL_ACCELERATION_STD**2][:size])
        for i in range(1, len(t)):
            dt = t[i] - t[i - 1]
            A, G, F = chain(order, dt)
            block = np.zeros((2 * size, 2 * size))
            block[:size, :size], block[:size, size:], block[size:, size:] = -A, q_c[j] * G @ G.T, A.T
            E = scipy.linalg.expm(block * dt)
            x, P = F @ x, F @ P @ F.T + E[size:, size:].T @ E[:size, size:]
            S = P[0, 0] + R
            K = P[:, 0] / S
            x, P = x + K * (q[i, j] - x[0]), (np.eye(size) - np.outer(K, [1.0] + [0.0] * order)) @ P
            assert estimates[i].v_hat[j] == pytest.approx(x[1], rel=1e-8, abs=1e-9)
            assert estimates[i].v_var[j] == pytest.approx(P[1, 1], rel=1e-7)
            if order == 2:
                assert estimates[i].a_hat[j] == pytest.approx(x[2], rel=1e-8, abs=1e-7)


def test_constant_velocity_filter_is_exact_on_a_ramp_after_convergence():
    t = jittered_times(3000, DT, seed=4)
    v = np.array([0.7, -1.3])
    q = np.array([0.1, 2.0]) + np.outer(t, v)
    est = KalmanCV(2, q_c=[1.0, 50.0])
    _, estimates = run(est, q, t)
    v_hat = np.array([e.v_hat for e in estimates])
    np.testing.assert_allclose(v_hat[-500:], np.broadcast_to(v, (500, 2)), rtol=0, atol=1e-9)
    assert np.max(np.abs(v_hat[1:20] - v)) > 1e-3  # it starts from v0 = 0: the transient is real


def test_constant_acceleration_filter_is_exact_on_a_parabola_and_cv_is_not():
    t = jittered_times(3000, DT, seed=5)
    v0, a = np.array([0.7, -1.3]), np.array([-2.0, 5.0])
    q = np.array([0.1, 2.0]) + np.outer(t, v0) + 0.5 * np.outer(t**2, a)
    v = v0 + np.outer(t, a)
    _, estimates = run(KalmanCA(2, q_c=[30.0, 3e3]), q, t)
    v_hat = np.array([e.v_hat for e in estimates])
    a_hat = np.array([e.a_hat for e in estimates])
    np.testing.assert_allclose(v_hat[-500:], v[-500:], rtol=0, atol=1e-8)
    np.testing.assert_allclose(a_hat[-500:], np.broadcast_to(a, (500, 2)), rtol=0, atol=1e-6)
    # the constant-velocity model lags a constant acceleration: a bias that does not go away
    _, cv = run(KalmanCV(2, q_c=[1.0, 50.0]), q, t)
    assert np.all(np.abs(cv[-1].v_hat - v[-1]) > 1e-3)


@pytest.mark.parametrize("cls,order", [(KalmanCV, 1), (KalmanCA, 2)])
def test_reported_variance_matches_the_error_on_its_own_model(cls, order):
    """On motions drawn from the filter's own model (white noise through the chain, jittered periods), the
    normalised squared velocity error averages 1: the reported variance is the real one."""
    n_joints, n_steps = 400, 400
    q_c, sigma = 20.0, 2e-3
    rng = np.random.default_rng(6)
    t = jittered_times(n_steps, DT, seed=7)
    size = order + 1
    x = np.zeros((n_joints, size))
    x[:, 1] = INITIAL_VELOCITY_STD * rng.standard_normal(n_joints)  # the filter's prior
    if order == 2:
        x[:, 2] = INITIAL_ACCELERATION_STD * rng.standard_normal(n_joints)
    truth = [x]
    for i in range(1, len(t)):
        dt = t[i] - t[i - 1]
        _, _, F = chain(order, dt)
        L = np.linalg.cholesky(q_c * process_noise(dt, order))
        x = x @ F.T + rng.standard_normal((n_joints, size)) @ L.T
        truth.append(x)
    truth = np.array(truth)
    q = truth[..., 0] + sigma * rng.standard_normal(truth.shape[:2])  # P_qq(0) = R: q0 is a measurement too
    _, estimates = run(cls(n_joints, q_c=q_c, sigma=sigma), q, t)
    err = np.array([e.v_hat for e in estimates]) - truth[..., 1]
    nees = err**2 / np.array([e.v_var for e in estimates])
    assert 0.9 < np.mean(nees[50:]) < 1.1
    assert 0.75 < np.mean(nees[-1]) < 1.25


def test_batched_parameter_sets_are_independent_filters():
    q_c = np.array([[1.0, 10.0], [100.0, 0.1]])
    est = KalmanCV(2, q_c=q_c)
    t = jittered_times(200, DT, seed=8)
    q = np.stack((np.sin(t), np.cos(t)), -1) + 1e-3 * np.random.default_rng(9).standard_normal((len(t), 2))
    _, batch = run(est, np.broadcast_to(q[:, None], (len(t), 2, 2)), t)
    for b in range(2):
        _, single = run(KalmanCV(2, q_c=q_c[b]), q, t)
        np.testing.assert_array_equal(np.array([e.v_hat[b] for e in batch]), np.array([e.v_hat for e in single]))


def test_measurement_noise_combines_sensor_noise_and_quantisation():
    est = KalmanCV(3, sigma=[1e-3, 0.0, 2e-3], quantum=[0.0, 6e-3, 3e-3])
    np.testing.assert_allclose(est.R, [1e-6, 3e-6, 4e-6 + 0.75e-6])
    with pytest.raises(ValueError, match="R must be > 0"):
        KalmanCV(2, sigma=0.0, quantum=0.0)
    with pytest.raises(ValueError, match="quantum must be >= 0"):
        KalmanCA(2, quantum=-1e-3)
    with pytest.raises(ValueError, match="q_c must be positive"):
        KalmanCA(2, q_c=0.0)


def test_registered_with_units_and_a_log_scale_for_the_process_noise():
    for name, unit in (("kalman-cv", "rad^2/s^3"), ("kalman-ca", "rad^2/s^5")):
        spec = REGISTRY[name]
        q_c, sigma, quantum = spec.parameters
        assert (q_c.name, q_c.unit, q_c.log_scale) == ("q_c", unit, True)
        assert (sigma.unit, quantum.unit) == ("rad", "rad")
        assert not spec.needs_model and not spec.needs_torque
