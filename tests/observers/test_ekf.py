"""The extended Kalman filters: the linear Kalman filter on a linear model, integral action, transition Jacobian, twins."""

from __future__ import annotations

import numpy as np
import pytest

import rovo
from rovo.studies.excitation import synthesize_logs
from rovo.logs import Log
from rovo.models import LinearServo, ServoParams
from rovo.observers import ExtendedKalmanDisturbanceFilter, ExtendedKalmanFilter
from rovo.observers.ekf import THESIS_SIGMA_Q, predicted_mean, transition
from rovo.observers.whole_log import estimate_log

PUMA = rovo.models.load("puma560-2dof")


def textbook_kalman(m, b, sigma_tau, sigma_q, sigma_d, y, u, dts, x0, P0):
    """The linear Kalman filter of the servo m q'' + b q' = u discretised as the module docstring says (Joseph form)."""
    xs, Ps = [x0], [P0]
    x, P = x0.copy(), P0.copy()
    with_d = sigma_d is not None
    for i in range(1, len(y)):
        dt = dts[i - 1]
        mb = m + dt * b
        Phi = np.array([[1.0, 0.5 * dt * (1.0 + m / mb)], [0.0, m / mb]])
        G = np.array([0.5 * dt * dt / mb, dt / mb])
        if with_d:
            Phi = np.block([[Phi, G[:, None]], [np.zeros((1, 2)), np.ones((1, 1))]])
            G = np.append(G, 0.0)
        Q = sigma_tau**2 * np.outer(G, G)
        if with_d:
            Q[2, 2] += sigma_d**2 * dt
        x = Phi @ x + G * u[i - 1]
        P = Phi @ P @ Phi.T + Q
        H = np.zeros((1, len(x)))
        H[0, 0] = 1.0
        S = H @ P @ H.T + sigma_q**2
        K = P @ H.T / S
        x = x + (K * (y[i] - x[0])).ravel()
        IKH = np.eye(len(x)) - K @ H
        P = IKH @ P @ IKH.T + sigma_q**2 * K @ K.T
        xs.append(x.copy())
        Ps.append(P.copy())
    return np.array(xs), np.array(Ps)


@pytest.mark.parametrize("disturbance", [False, True])
def test_on_a_linear_model_it_is_the_linear_kalman_filter(disturbance):
    m, b = 1.166, 4.54
    servo = LinearServo(ServoParams(m=m, b=b))
    rng = np.random.default_rng(0)
    N = 400
    dts = 0.004 + rng.uniform(-5e-4, 5e-4, N - 1)
    y = np.cumsum(np.r_[0.0, 0.01 * rng.standard_normal(N - 1)])
    u = 2.0 * rng.standard_normal(N)
    kw = dict(sigma_tau=0.7, sigma_q=2e-3, v0_std=0.5, prediction="euler")  # the first-order step (ROS2: test_ekf_ros2.py)
    if disturbance:
        est = ExtendedKalmanDisturbanceFilter(servo, sigma_d=0.3, d0_std=4.0, **kw)
        x0, P0 = np.array([y[0], 0.1, 0.0]), np.diag([2e-3**2, 0.5**2, 4.0**2])
    else:
        est = ExtendedKalmanFilter(servo, **kw)
        x0, P0 = np.array([y[0], 0.1]), np.diag([2e-3**2, 0.5**2])
    xs, Ps = textbook_kalman(m, b, 0.7, 2e-3, 0.3 if disturbance else None, y, u, dts, x0, P0)
    state = est.init(np.array([y[0]]), np.array([0.1]))
    np.testing.assert_allclose(state.P, P0)
    for i in range(1, N):
        state, out = est.step(state, np.array([y[i]]), np.array([u[i - 1]]), dts[i - 1])
        np.testing.assert_allclose(state.x, xs[i], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(state.P, Ps[i], rtol=1e-8, atol=1e-16)
        np.testing.assert_allclose(out.v_var, Ps[i][1, 1], rtol=1e-8)
        if disturbance:
            np.testing.assert_allclose(out.d_hat, xs[i][2], rtol=1e-9, atol=1e-12)


def test_a_stiff_joint_is_damped_for_any_period():
    """b/m * dt = 40: an explicit step would multiply the velocity error by -39; this one by 1/41."""
    m, b, dt = 0.01, 100.0, 0.004
    servo = LinearServo(ServoParams(m=m, b=b))
    Phi, _ = transition(*servo.fdyn_damped_derivatives(np.zeros(1), np.zeros(1), np.zeros(1), np.array([dt * b])), dt, False)
    np.testing.assert_allclose(Phi[1, 1], 1.0 / (1.0 + dt * b / m))
    rng = np.random.default_rng(1)
    t = np.arange(2000) * dt
    v_true = 0.3 * np.sin(2 * t)  # tau = m a + b v drives the joint along q = 0.15 (1 - cos 2t)
    q_true = 0.15 * (1 - np.cos(2 * t))
    tau = m * 0.6 * np.cos(2 * t) + b * v_true
    q = q_true + THESIS_SIGMA_Q * rng.standard_normal(t.shape)
    out = estimate_log(servo, Log(t, q[:, None], tau[:, None]), "ekf")
    assert np.all(np.isfinite(out.v_hat))
    assert np.sqrt(np.mean((out.v_hat[500:, 0] - v_true[500:]) ** 2)) < 0.05


@pytest.mark.parametrize("name", ["puma560-2dof", "ur5"])
def test_the_transition_is_the_jacobian_of_the_predicted_mean(name):
    """Finite differences of the prediction s^- (with E held) against Phi and Gamma."""
    if name == "ur5":
        pytest.importorskip("pinocchio")
        from rovo.models.urdf import example_robot, from_urdf

        model = from_urdf(example_robot("ur5"), damping=[20.0] * 6)
    else:
        model = PUMA
    n, dt = model.n_dof, 0.004
    rng = np.random.default_rng(2)
    x = np.concatenate((model.q_reference + 0.3 * rng.standard_normal(n), rng.standard_normal(n), rng.standard_normal(n)))
    tau = model.g(x[:n]) + rng.standard_normal(n)
    e = dt * model.friction_slope(x[n:2 * n])

    def mean(x, tau=tau):
        return predicted_mean(x, model.fdyn_damped(x[:n], x[n:2 * n], tau + x[2 * n:], e), dt, n)

    Phi, Gamma = transition(*model.fdyn_damped_derivatives(x[:n], x[n:2 * n], tau + x[2 * n:], e), dt, True)
    h = 1e-6
    fd = np.stack([(mean(x + h * ej) - mean(x - h * ej)) / (2 * h) for ej in np.eye(3 * n)], -1)
    np.testing.assert_allclose(Phi, fd, rtol=1e-6, atol=1e-9)
    fd_tau = np.stack([(mean(x, tau + h * ej) - mean(x, tau - h * ej)) / (2 * h) for ej in np.eye(n)], -1)
    np.testing.assert_allclose(Gamma, fd_tau, rtol=1e-6, atol=1e-6 * np.max(np.abs(Gamma)))


@pytest.fixture(scope="module")
def offset_log():
    (syn,) = synthesize_logs(PUMA, n_logs=1, duration=12.0, seed=3)
    dtau = np.array([5.0, -2.0])
    return Log(syn.log.t, syn.log.q, syn.log.tau - dtau), syn.v, dtau


def test_the_disturbance_filter_has_no_bias_under_a_torque_offset(offset_log):
    log, v_true, dtau = offset_log
    late = log.t > 6.0
    plain = estimate_log(PUMA, log, "ekf")
    with_d = estimate_log(PUMA, log, "ekf-disturbance")
    bias_plain = np.mean(plain.v_hat[late] - v_true[late], axis=0)
    bias_d = np.mean(with_d.v_hat[late] - v_true[late], axis=0)
    assert np.all(np.abs(bias_plain) > 0.01), bias_plain  # the plain filter trusts the model and is biased
    assert np.all(np.abs(bias_d) < 0.03 * np.abs(bias_plain)), (bias_d, bias_plain)
    np.testing.assert_allclose(with_d.extras["d_hat"][late].mean(axis=0), dtau, rtol=0.02)
    assert np.all(with_d.extras["v_var"][late] > 0)
    assert np.all(with_d.extras["v_var"][-1] < with_d.extras["v_var"][0])


@pytest.mark.parametrize("cls", [ExtendedKalmanFilter, ExtendedKalmanDisturbanceFilter])
def test_streaming_equals_functional_on_the_panda(cls):
    pytest.importorskip("pinocchio")
    from rovo.models.urdf import example_robot, from_urdf

    arm = from_urdf(example_robot("panda"), coulomb=[0.5] * 7)  # Coulomb: the friction slope changes every sample
    n = arm.n_dof
    rng = np.random.default_rng(3)
    dts = 0.001 + rng.uniform(-1e-4, 1e-4, 300)
    t = np.r_[0.0, np.cumsum(dts)]
    q = arm.q_reference + 0.2 * np.sin(np.outer(t, rng.uniform(1, 3, n))) + THESIS_SIGMA_Q * rng.standard_normal((301, n))
    tau = arm.g(q) + rng.standard_normal((301, n))
    stream = cls(arm, sigma_tau=0.5).stream(0.001)
    functional = stream.estimator
    state = functional.init(q[0])
    got = stream.reset(q[0])
    for i in range(1, 301):
        state, out = functional.step(state, q[i], tau[i - 1], dts[i - 1])
        got = stream.update(q[i], tau[i - 1], dt=dts[i - 1])
        np.testing.assert_allclose(got, out.v_hat, rtol=0, atol=1e-12)
    for a, b in zip(stream.estimate, out):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(stream.state.P, state.P, rtol=1e-9, atol=1e-16)


def test_bad_parameters_and_models_are_named():
    with pytest.raises(ValueError, match="sigma_tau must be positive"):
        ExtendedKalmanFilter(PUMA, sigma_tau=0.0)
    with pytest.raises(ValueError, match="sigma_q must have 2 entries"):
        ExtendedKalmanFilter(PUMA, sigma_q=[1e-3] * 3)
    with pytest.raises(ValueError, match="sigma_d must be positive"):
        ExtendedKalmanDisturbanceFilter(PUMA, sigma_d=-1.0)
    with pytest.raises(ValueError, match="puma560-3dof-planar.*no forward-dynamics derivatives"):
        rovo.observers.get("ekf").build(rovo.models.load("puma560-3dof-planar"))
