"""The ROS2 prediction of the extended Kalman filters: exact on a linear model, second order, L-stable, one stream."""

from __future__ import annotations

import numpy as np
import pytest

import rovo
from rovo.models import LinearServo, ServoParams
from rovo.observers import ExtendedKalmanDisturbanceFilter, ExtendedKalmanFilter
from rovo.observers.ekf import ROS2_GAMMA, THESIS_SIGMA_Q, ros2_prediction

PUMA = rovo.models.load("puma560-2dof")


def stability_function(Z: np.ndarray) -> np.ndarray:
    """R(Z) = (I - gamma Z)^-2 (I + (1 - 2 gamma) Z), the ROS2 step of x' = A x with Z = h A (dense, independent)."""
    eye = np.eye(Z.shape[0])
    W_inv = np.linalg.inv(eye - ROS2_GAMMA * Z)
    return W_inv @ W_inv @ (eye + (1 - 2 * ROS2_GAMMA) * Z)


def servo_kalman(m, b, sigma_tau, sigma_q, sigma_d, y, u, dts, x0, P0):
    """The linear Kalman filter of m q'' + b q' = u + d with the ROS2 transition R(h A_aug) of the augmented (q, v[, d], u)."""
    with_d = sigma_d is not None
    A = np.array([[0, 1, 0, 0], [0, -b / m, 1 / m, 1 / m], [0, 0, 0, 0], [0, 0, 0, 0]], dtype=float)
    if not with_d:
        A = A[np.ix_([0, 1, 3], [0, 1, 3])]
    k = A.shape[0] - 1
    x, P, xs, Ps = x0.copy(), P0.copy(), [x0], [P0]
    for i in range(1, len(y)):
        R = stability_function(dts[i - 1] * A)
        Phi, G = R[:k, :k], R[:k, k]
        x = Phi @ x + G * u[i - 1]
        P = Phi @ P @ Phi.T + sigma_tau**2 * np.outer(G, G)
        if with_d:
            P[2, 2] += sigma_d**2 * dts[i - 1]
        K = P[:, 0] / (P[0, 0] + sigma_q**2)
        x = x + K * (y[i] - x[0])
        P = P - np.outer(K, P[0])
        xs.append(x.copy())
        Ps.append(P.copy())
    return np.array(xs), np.array(Ps)


@pytest.mark.parametrize("disturbance", [False, True])
def test_on_a_linear_model_it_is_the_kalman_filter_of_the_ros2_step(disturbance):
    m, b = 1.166, 4.54
    servo = LinearServo(ServoParams(m=m, b=b))
    rng = np.random.default_rng(1)
    N = 300
    dts = 0.004 + rng.uniform(-5e-4, 5e-4, N - 1)
    y = np.cumsum(np.r_[0.0, 0.01 * rng.standard_normal(N - 1)])
    u = 2.0 * rng.standard_normal(N)
    kw = dict(sigma_tau=0.7, sigma_q=2e-3, v0_std=0.5, prediction="ros2")
    if disturbance:
        est = ExtendedKalmanDisturbanceFilter(servo, sigma_d=0.3, d0_std=4.0, **kw)
        x0, P0 = np.array([y[0], 0.1, 0.0]), np.diag([2e-3**2, 0.5**2, 4.0**2])
    else:
        est = ExtendedKalmanFilter(servo, **kw)
        x0, P0 = np.array([y[0], 0.1]), np.diag([2e-3**2, 0.5**2])
    xs, Ps = servo_kalman(m, b, 0.7, 2e-3, 0.3 if disturbance else None, y, u, dts, x0, P0)
    state = est.init(np.array([y[0]]), np.array([0.1]))
    for i in range(1, N):
        state, _ = est.step(state, np.array([y[i]]), np.array([u[i - 1]]), dts[i - 1])
        np.testing.assert_allclose(state.x, xs[i], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(state.P, Ps[i], rtol=1e-8, atol=1e-16)


def rk4_reference(x, tau, h, steps=400):
    """The PUMA's motion over h with tau held, by RK4 on a fine grid (the truth of the local error)."""
    n = PUMA.n_dof

    def f(z):
        return np.concatenate([z[n:], PUMA.fdyn(z[:n], z[n:], tau)])

    z, dt = x.copy(), h / steps
    for _ in range(steps):
        k1 = f(z)
        k2 = f(z + 0.5 * dt * k1)
        k3 = f(z + 0.5 * dt * k2)
        k4 = f(z + dt * k3)
        z = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return z


def test_the_mean_is_second_order_on_the_puma():
    """Local error O(h^3): halving the period divides it by about 8 (the Euler step's by 4)."""
    x = np.array([0.3, -0.8, 1.5, -2.0])
    tau = np.array([20.0, -5.0])
    errors = []
    for h in (0.016, 0.008, 0.004):
        mean, _, _ = ros2_prediction(PUMA, x, tau, h, False)
        errors.append(np.linalg.norm(mean - rk4_reference(x, tau, h)))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(ratios > 6.5) and np.all(ratios < 9.5), ratios


def test_a_stiff_joint_is_damped_not_reflected():
    """b/m * dt = 1e4: L-stable, the velocity transition is R(-1e4) = 1.3e-4 (an A-stable trapezoid would give -1)."""
    m, b, dt = 0.01, 100.0, 1.0
    servo = LinearServo(ServoParams(m=m, b=b))
    _, Phi, _ = ros2_prediction(servo, np.zeros(2), np.zeros(1), dt, False)
    z = -b / m * dt
    expected = (1 + (1 - 2 * ROS2_GAMMA) * z) / (1 - ROS2_GAMMA * z) ** 2
    np.testing.assert_allclose(Phi[1, 1], expected, rtol=1e-9)
    assert abs(Phi[1, 1]) < 2e-4


def test_batched_prediction_equals_looped():
    rng = np.random.default_rng(4)
    x = rng.uniform(-1, 1, (5, 6))
    tau = rng.uniform(-10, 10, (5, 2))
    mean, Phi, Gamma = ros2_prediction(PUMA, x, tau, 0.004, True)
    for k in range(5):
        m1, P1, G1 = ros2_prediction(PUMA, x[k], tau[k], 0.004, True)
        np.testing.assert_allclose(mean[k], m1, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(Phi[k], P1, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(Gamma[k], G1, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("cls, steps", [(ExtendedKalmanFilter, 1), (ExtendedKalmanDisturbanceFilter, 1), (ExtendedKalmanFilter, 2)])
def test_streaming_equals_functional_on_the_panda(cls, steps):
    pytest.importorskip("pinocchio")
    from rovo.models.urdf import example_robot, from_urdf

    arm = from_urdf(example_robot("panda"), coulomb=[0.5] * 7)
    n = arm.n_dof
    rng = np.random.default_rng(3)
    dts = 0.001 + rng.uniform(-1e-4, 1e-4, 200)
    t = np.r_[0.0, np.cumsum(dts)]
    q = arm.q_reference + 0.2 * np.sin(np.outer(t, rng.uniform(1, 3, n))) + THESIS_SIGMA_Q * rng.standard_normal((201, n))
    tau = arm.g(q) + rng.standard_normal((201, n))
    stream = cls(arm, sigma_tau=0.5, prediction="ros2", steps_per_period=steps).stream(0.001)
    functional = stream.estimator
    state = functional.init(q[0])
    stream.reset(q[0])
    for i in range(1, 201):
        state, out = functional.step(state, q[i], tau[i - 1], dts[i - 1])
        got = stream.update(q[i], tau[i - 1], dt=dts[i - 1])
        np.testing.assert_allclose(got, out.v_hat, rtol=0, atol=1e-11)
    np.testing.assert_allclose(stream.state.P, state.P, rtol=1e-9, atol=1e-16)


def test_the_second_order_step_lowers_the_exact_model_floor():
    """Exact-model PUMA log at 250 Hz, small sigma_tau: the first-order step's error is its discretisation, ROS2's far less."""
    from rovo.studies.excitation import synthesize_logs
    from rovo.observers.whole_log import estimate_velocities

    syn = synthesize_logs(PUMA, n_logs=1, duration=4.0, rate=250.0, sigma=THESIS_SIGMA_Q, seed=0)[0]
    late = syn.log.t > 1.0
    err = {}
    for prediction in ("euler", "ros2"):
        v = estimate_velocities(PUMA, syn.log, "ekf", sigma_tau=0.01, prediction=prediction)
        err[prediction] = np.sqrt(np.mean((v[late] - syn.v[late]) ** 2, axis=0))
    assert np.all(err["ros2"] < 0.5 * err["euler"]), err


def test_steps_per_period_chain_the_step_and_need_ros2():
    """Two half steps chained: the mean of two ROS2 steps of dt/2, Phi = Phi_2 Phi_1, Gamma = Phi_2 Gamma_1 + Gamma_2."""
    x, tau = np.array([0.3, -0.8, 1.5, -2.0]), np.array([20.0, -5.0])
    m1, P1, G1 = ros2_prediction(PUMA, x, tau, 0.002, False)
    m2, P2, G2 = ros2_prediction(PUMA, m1, tau, 0.002, False)
    mean, Phi, Gamma = ExtendedKalmanFilter(PUMA, steps_per_period=2).predict(x, tau, 0.004)
    np.testing.assert_allclose(mean, m2, rtol=1e-14)
    np.testing.assert_allclose(Phi, P2 @ P1, rtol=1e-13)
    np.testing.assert_allclose(Gamma, P2 @ G1 + G2, rtol=1e-13)
    with pytest.raises(ValueError, match="steps_per_period applies to prediction=ros2"):
        ExtendedKalmanFilter(PUMA, steps_per_period=2, prediction="euler")
