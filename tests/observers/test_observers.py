"""Velocity estimators (SPEC 2.1, 2.4, 8): twin forms, update rules, convergence, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

import rovo
from rovo.models import LinearServo, ServoParams
from rovo.observers import BackwardDifference, FilteredDifference, ReducedOrderObserver

PUMA = rovo.models.load("puma560-2dof")
DT = 0.004
N_STEPS = 5000
SIGMA = np.deg2rad(0.0818)


def analytic_motion(t, phase=0.0):
    """A smooth PUMA motion q(t) with its velocity and acceleration (rad, rad/s, rad/s^2)."""
    w = np.array([2 * np.pi * 0.23, 2 * np.pi * 0.37])
    A = np.array([0.8, 1.1])
    c = np.array([0.4, 0.9])
    arg = np.outer(t, w) + phase
    return c + A * np.sin(arg), A * w * np.cos(arg), -A * w**2 * np.sin(arg)


def realistic_signal(seed=0, phase=0.0, n_steps=N_STEPS, dt=DT):
    """Noisy measured positions and a torque that varies (inverse dynamics + a disturbance)."""
    t = np.arange(n_steps + 1) * dt
    q, v, a = analytic_motion(t, phase)
    rng = np.random.default_rng(seed)
    tau = PUMA.inverse_dynamics(q, v, a) + np.stack((8 * np.sin(2 * np.pi * 1.3 * t), 3 * np.cos(2 * np.pi * 2.1 * t)), -1)
    q_meas = q + SIGMA * rng.standard_normal(q.shape)
    return t, q_meas, tau, v


def run_streaming(est, q_meas, tau, v0=None):
    out = [est.reset(q_meas[0], v0)]
    for i in range(1, len(q_meas)):
        out.append(est.update(q_meas[i], tau[i - 1]))
    return np.array(out)


def run_functional(est, q_meas, tau, dt, v0=None):
    """q_meas, tau shaped (N, ..., n); returns (N, ..., n)."""
    state = est.init(q_meas[0], v0)
    out = [np.zeros_like(q_meas[0]) if v0 is None else np.broadcast_to(v0, q_meas[0].shape)]
    for i in range(1, len(q_meas)):
        state, (v_hat,) = est.step(state, q_meas[i], tau[i - 1], dt)
        out.append(v_hat)
    return np.array(out)


# ----------------------------------------------------------------------------- twin tests


@pytest.mark.parametrize("disc", ["euler", "zoh"])
def test_reduced_order_streaming_equals_functional(disc):
    t, q_meas, tau, v = realistic_signal()
    K = [20.0, 15.0]
    v0 = np.array([0.3, -0.2])
    stream = run_streaming(rovo.ReducedOrderObserver(PUMA, K, discretisation=disc).stream(DT), q_meas, tau, v0)
    func = run_functional(ReducedOrderObserver(PUMA, K, disc), q_meas, tau, DT, v0)
    assert stream.shape == (N_STEPS + 1, 2)
    np.testing.assert_allclose(stream, func, rtol=0, atol=1e-12)
    # a realistic run: the estimate actually tracks the true velocity
    err = stream[250:] - v[250:]
    assert np.sqrt(np.mean(err**2)) < 0.1


@pytest.mark.parametrize(
    "make_stream, make_func",
    [
        (lambda: rovo.FilteredDifference(PUMA, [30.0, 20.0]).stream(DT), lambda: FilteredDifference(PUMA, [30.0, 20.0])),
        (lambda: rovo.BackwardDifference(PUMA).stream(DT), lambda: BackwardDifference(PUMA)),
    ],
    ids=["filtered", "backward"],
)
def test_baseline_streaming_equals_functional(make_stream, make_func):
    t, q_meas, tau, v = realistic_signal(seed=3)
    v0 = np.array([0.1, 0.2])
    stream = run_streaming(make_stream(), q_meas, tau, v0)
    func = run_functional(make_func(), q_meas, tau, DT, v0)
    np.testing.assert_allclose(stream, func, rtol=0, atol=1e-12)


@pytest.mark.parametrize("disc", ["euler", "zoh"])
def test_functional_batch_equals_single_streaming_runs(disc):
    B, n_steps = 3, 1500
    signals = [realistic_signal(seed=s, phase=0.7 * s, n_steps=n_steps) for s in range(B)]
    q_b = np.stack([s[1] for s in signals], 1)  # (N, B, n)
    tau_b = np.stack([s[2] for s in signals], 1)
    v0 = np.array([[0.0, 0.0], [0.5, -0.5], [1.0, 0.2]])
    K = [25.0, 18.0]
    batched = run_functional(ReducedOrderObserver(PUMA, K, disc), q_b, tau_b, DT, v0)
    assert batched.shape == (n_steps + 1, B, 2)
    for b in range(B):
        single = run_streaming(rovo.ReducedOrderObserver(PUMA, K, discretisation=disc).stream(DT), q_b[:, b], tau_b[:, b], v0[b])
        np.testing.assert_allclose(batched[:, b], single, rtol=0, atol=1e-12)


def test_functional_batch_of_gains_equals_single_runs():
    n_steps = 1000
    _, q_meas, tau, _ = realistic_signal(seed=5, n_steps=n_steps)
    K = np.array([[5.0, 5.0], [20.0, 10.0], [80.0, 40.0]])
    q_b = np.repeat(q_meas[:, None], 3, 1)
    tau_b = np.repeat(tau[:, None], 3, 1)
    batched = run_functional(ReducedOrderObserver(PUMA, K, "zoh"), q_b, tau_b, DT)
    for b in range(3):
        single = run_streaming(rovo.ReducedOrderObserver(PUMA, K[b]).stream(DT), q_meas, tau)
        np.testing.assert_allclose(batched[:, b], single, rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------- update rules


def _puma_psi_by_hand(q, x, tau):
    """psi of (3.4b) from the printed PUMA matrices of 3.5.1."""
    h0, h1, h2, g1, g2, im1, im2, f1, f2 = 2.08, 0.373, 0.336, 37.2, 8.47, 4.71, 0.83, 27.6, 4.54
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    H = np.array([[im1 + h0 + 2 * h1 * c2, h2 + h1 * c2], [h2 + h1 * c2, im2 + h2]])
    C = h1 * s2 * np.array([[-x[1], -(x[0] + x[1])], [x[0], 0.0]])
    F = np.diag([f1, f2])
    g = np.array([g1 * math.cos(q[0]) + g2 * math.cos(q[0] + q[1]), g2 * math.cos(q[0] + q[1])])
    return np.linalg.solve(H, tau - C @ x - F @ x - g)


def test_euler_update_is_3_4a():
    K = np.array([20.0, 12.0])
    q_prev, q_now = np.array([0.3, -1.1]), np.array([0.305, -1.094])
    x_prev = np.array([1.2, 0.8])
    tau_prev = np.array([40.0, -7.0])
    obs = rovo.ReducedOrderObserver(PUMA, K, discretisation="euler").stream(DT)
    obs.reset(q_prev, x_prev)
    got = obs.update(q_now, tau_prev)
    psi = _puma_psi_by_hand(q_prev, x_prev, tau_prev)
    expected = x_prev + K * (q_now - q_prev) + DT * (psi - K * x_prev)  # (3.4a)
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-13)
    # the functional form agrees
    state = ReducedOrderObserver(PUMA, K, "euler").init(q_prev, x_prev)
    _, (v_hat,) = ReducedOrderObserver(PUMA, K, "euler").step(state, q_now, tau_prev, DT)
    np.testing.assert_allclose(v_hat, expected, rtol=1e-13, atol=1e-13)


def test_zoh_step_is_exact_solution_of_linear_part():
    """One ZOH step equals the exact solution of xdot = -K x + psi(i-1) + K dq/dt over dt (expm)."""
    servo = rovo.models.load("servo")
    K, dt = 30.0, 0.01
    x0, q0, q1, tau = 0.7, 0.2, 0.215, 3.0
    psi = (tau - 4.54 * x0) / 1.166
    u = psi + K * (q1 - q0) / dt
    M = np.array([[-K, u], [0.0, 0.0]])
    exact = (scipy.linalg.expm(M * dt) @ np.array([x0, 1.0]))[0]
    obs = rovo.ReducedOrderObserver(servo, [K], discretisation="zoh").stream(dt)
    obs.reset([q0], [x0])
    np.testing.assert_allclose(obs.update([q1], [tau]), [exact], rtol=1e-13)


@pytest.mark.parametrize("disc", ["euler", "zoh"])
def test_servo_observer_error_recursion_closed_form(disc):
    """Frictionless servo (b = 0) under a constant torque: q'' = u/m, so psi is exact and the
    estimation error obeys x~(i) = a x~(i-1) + c with closed-form a, c (derived by hand):

    ZOH:   a = exp(-k dt),  c = (u dt/m)(1 - phi - k dt phi / 2),  phi = (1 - a)/(k dt)
    Euler: a = 1 - k dt,    c = -u k dt^2 / (2 m)
    """
    m, u, K, dt = 0.9, 2.5, 40.0, 0.005
    servo = LinearServo(ServoParams(m=m, b=0.0))
    kdt = K * dt
    if disc == "zoh":
        a = math.exp(-kdt)
        phi = (1 - a) / kdt
        c = (u * dt / m) * (1 - phi - kdt * phi / 2)
    else:
        a, c = 1 - kdt, -u * K * dt**2 / (2 * m)
    n = 200
    t = np.arange(n + 1) * dt
    q0, v0 = 0.1, -0.4
    q = q0 + v0 * t + u * t**2 / (2 * m)
    v = v0 + u * t / m
    x_err0 = 1.5
    obs = rovo.ReducedOrderObserver(servo, [K], discretisation=disc).stream(dt)
    est = [obs.reset([q[0]], [v[0] - x_err0])[0]]
    for i in range(1, n + 1):
        est.append(obs.update([q[i]], [u])[0])
    err = v - np.array(est)
    i = np.arange(n + 1)
    expected = a**i * x_err0 + c * (1 - a**i) / (1 - a)
    np.testing.assert_allclose(err, expected, rtol=1e-9, atol=1e-11)


def test_zoh_tends_to_euler_as_dt_to_zero():
    K = np.array([20.0, 12.0])
    q0 = np.array([0.3, -1.1])
    x0 = np.array([1.2, 0.8])
    tau = np.array([40.0, -7.0])
    qdot = np.array([1.0, 0.7])
    diffs = []
    for dt in (1e-2, 1e-3, 1e-4):
        q1 = q0 + qdot * dt
        res = {}
        for disc in ("euler", "zoh"):
            obs = rovo.ReducedOrderObserver(PUMA, K, discretisation=disc).stream(dt)
            obs.reset(q0, x0)
            res[disc] = obs.update(q1, tau)
        diffs.append(np.max(np.abs(res["zoh"] - res["euler"])))
    # the two rules agree to first order in K dt: the one-step difference is O(dt^2)
    assert diffs[0] > diffs[1] > diffs[2]
    assert 70 < diffs[0] / diffs[1] < 130
    assert 70 < diffs[1] / diffs[2] < 130


# ----------------------------------------------------------------------------- convergence


def _run_exact(obs, K, n_steps, dt, x_err0):
    plant = rovo.RK4Plant(PUMA, substeps=8)
    q, v = np.array([0.3, 0.8]), np.array([0.5, -0.3])
    x_hat = obs.reset(q, v + x_err0)
    errs = [x_hat - v]
    for i in range(1, n_steps + 1):
        t = (i - 1) * dt
        tau = PUMA.g(q) + np.array([20 * np.sin(2 * np.pi * 0.5 * t), 5 * np.cos(2 * np.pi * 0.7 * t)])
        q, v = plant.advance(q, v, tau, dt)
        errs.append(obs.update(q, tau) - v)
    return np.arange(n_steps + 1) * dt, np.array(errs)


@pytest.mark.parametrize("disc", ["euler", "zoh"])
def test_observer_error_decays_like_exp_minus_Kt(disc):
    K, dt = 20.0, 0.002
    x_err0 = np.array([1.0, -1.0])
    t, errs = _run_exact(rovo.ReducedOrderObserver(PUMA, [K, K], discretisation=disc).stream(dt), K, 300, dt, x_err0)
    e = np.max(np.abs(errs), axis=1)
    e0 = e[0]
    floor = 5e-3  # discretisation bias of a held psi, O(dt)
    # never slower than exp(-K t) (friction only speeds the decay, (3.5)) ...
    assert np.all(e <= 1.05 * e0 * np.exp(-K * t) + floor)
    # ... and not much faster: rate about K + lambda(H^-1 F) ~ K + 4 while above the floor
    early = t <= 2.0 / K
    assert np.all(e[early] >= 0.5 * e0 * np.exp(-(K + 10.0) * t[early]))
    # after five time constants the error has dropped by more than a factor 100
    assert e[int(round(5 / K / dt))] < e0 / 100


def test_zoh_stable_where_euler_is_rejected():
    dt = 0.002
    K = 5.0 / dt  # K dt = 5
    with pytest.raises(ValueError, match="K \\* dt"):
        rovo.ReducedOrderObserver(PUMA, [K, K], discretisation="euler").stream(dt)
    with pytest.raises(ValueError, match="K \\* dt"):
        rovo.ReducedOrderObserver(PUMA, [K, K], discretisation="euler").stream(1.0 / K * 2.0)  # K dt = 2 exactly
    t, errs = _run_exact(rovo.ReducedOrderObserver(PUMA, [K, K], discretisation="zoh").stream(dt), K, 1000, dt, np.array([1.0, -1.0]))
    e = np.max(np.abs(errs), axis=1)
    assert np.all(np.isfinite(e))
    assert np.max(e[5:]) < 0.01  # converged within a few samples and stays there
    # the functional Euler step rejects K dt >= 2 as well
    est = ReducedOrderObserver(PUMA, [K, K], "euler")
    with pytest.raises(ValueError, match="K \\* dt"):
        est.step(est.init(np.zeros(2)), np.zeros(2), np.zeros(2), dt)


# ----------------------------------------------------------------------------- filtered difference (3.11c)


def test_filtered_difference_reset_with_v0_on_ramp():
    K_f = np.array([30.0, 20.0])
    q0, v0 = np.array([0.2, -0.4]), np.array([0.9, -0.35])
    est = rovo.FilteredDifference(PUMA, K_f).stream(DT)
    assert np.array_equal(est.reset(q0, v0), v0)
    t = np.arange(1, 200) * DT
    ramp = q0 + np.outer(t, v0)
    first = est.update(ramp[0])
    np.testing.assert_allclose(first, v0, rtol=1e-12, atol=1e-12)
    rest = np.array([est.update(q) for q in ramp[1:]])
    np.testing.assert_allclose(rest, np.broadcast_to(v0, rest.shape), rtol=1e-9, atol=1e-9)


def test_filtered_difference_step_closed_form():
    """q_n jumps from q0 to Q after reset: (3.11c) gives 0 for the first update (one sample of
    delay), then K_f (Q - q0) (1 - dt K_f)^(i-2) for i >= 2."""
    K_f = np.array([30.0, 20.0])
    dt = 0.004
    q0, Q = np.array([0.1, 0.5]), np.array([0.3, 0.2])
    est = rovo.FilteredDifference(PUMA, K_f).stream(dt)
    est.reset(q0)
    out = np.array([est.update(Q) for _ in range(100)])  # samples i = 1..100
    np.testing.assert_allclose(out[0], 0.0, atol=1e-15)
    i = np.arange(2, 101)[:, None]
    expected = K_f * (Q - q0) * (1 - dt * K_f) ** (i - 2)
    np.testing.assert_allclose(out[1:], expected, rtol=1e-9, atol=1e-12)
    # the filtered position approaches Q and the integral of the estimate is the step
    np.testing.assert_allclose(np.sum(out, 0) * dt, (Q - q0) * (1 - (1 - dt * K_f) ** 99), rtol=1e-9)


def test_backward_difference_closed_form():
    dt = 0.01
    est = rovo.BackwardDifference(PUMA).stream(dt)
    t = np.arange(50) * dt
    q = np.stack((0.3 + 2 * t**2, -1 + np.sin(t)), -1)
    est.reset(q[0])
    out = np.array([est.update(qi) for qi in q[1:]])
    np.testing.assert_allclose(out, (q[1:] - q[:-1]) / dt, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out[:, 0], 2 * (t[1:] + t[:-1]), rtol=1e-10)  # exact for a quadratic's midpoint


# ----------------------------------------------------------------------------- validation (SPEC 8)


def _estimators():
    return [
        ("reduced", rovo.ReducedOrderObserver(PUMA, [20.0, 20.0]).stream(DT)),
        ("filtered", rovo.FilteredDifference(PUMA, [30.0, 20.0]).stream(DT)),
        ("backward", rovo.BackwardDifference(PUMA).stream(DT)),
    ]


@pytest.mark.parametrize("idx", range(3), ids=["reduced", "filtered", "backward"])
def test_update_before_reset_raises(idx):
    _, est = _estimators()[idx]
    with pytest.raises(RuntimeError, match="reset"):
        est.update([0.0, 0.0], [0.0, 0.0])


@pytest.mark.parametrize("idx", range(3), ids=["reduced", "filtered", "backward"])
@pytest.mark.parametrize(
    "q, tau, name",
    [
        ([0.1, 0.2, 0.3], [0.0, 0.0], "q"),
        ([0.1], [0.0, 0.0], "q"),
        ([[0.1, 0.2]], [0.0, 0.0], "q"),
        (np.zeros((2, 1)), [0.0, 0.0], "q"),
        (0.1, [0.0, 0.0], "q"),
        ([np.nan, 0.2], [0.0, 0.0], "q"),
        ([0.1, np.inf], [0.0, 0.0], "q"),
        ([0.1, 0.2], [0.0, 0.0, 1.0], "tau_prev"),
        ([0.1, 0.2], [np.nan, 0.0], "tau_prev"),
    ],
)
def test_update_rejects_bad_input_naming_argument(idx, q, tau, name):
    _, est = _estimators()[idx]
    est.reset([0.1, 0.2])
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        est.update(q, tau)
    # a rejected update leaves the estimator usable
    assert np.all(np.isfinite(est.update([0.1, 0.2], [0.0, 0.0])))


def test_reduced_order_requires_torque():
    est = rovo.ReducedOrderObserver(PUMA, [20.0, 20.0]).stream(DT)
    est.reset([0.1, 0.2])
    with pytest.raises(ValueError, match="tau_prev"):
        est.update([0.1, 0.2])


@pytest.mark.parametrize("idx", range(3), ids=["reduced", "filtered", "backward"])
@pytest.mark.parametrize("q0, v0, name", [([np.nan, 0.0], None, "q0"), ([0.0, 0.0, 0.0], None, "q0"), ([0.0, 0.0], [0.0], "v0"), ([0.0, 0.0], [np.inf, 0.0], "v0")])
def test_reset_rejects_bad_input_naming_argument(idx, q0, v0, name):
    _, est = _estimators()[idx]
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        est.reset(q0, v0)


@pytest.mark.parametrize("shape", [(3, 2), (1, 2)])
def test_reset_rejects_batched_q0_naming_it(shape):
    est = rovo.ReducedOrderObserver(PUMA, [20.0, 20.0]).stream(DT)
    with pytest.raises(ValueError, match=r"\bq0\b"):
        est.reset(np.zeros(shape))


@pytest.mark.parametrize("dt", [0.0, -0.004, np.nan, np.inf])
def test_dt_must_be_positive(dt):
    for make in (
        lambda: rovo.ReducedOrderObserver(PUMA, [20.0, 20.0]).stream(dt),
        lambda: rovo.FilteredDifference(PUMA, [30.0, 20.0]).stream(dt),
        lambda: rovo.BackwardDifference(PUMA).stream(dt),
    ):
        with pytest.raises(ValueError, match=r"\bdt\b"):
            make()
    for _, est in _estimators():
        est.reset([0.1, 0.2])
        with pytest.raises(ValueError, match=r"\bdt\b"):
            est.update([0.1, 0.2], [0.0, 0.0], dt=dt)


@pytest.mark.parametrize("K", [[0.0, 20.0], [20.0, -1.0], [np.nan, 20.0], [20.0], [20.0, 20.0, 20.0], -3.0])
def test_gains_must_be_positive_per_joint(K):
    with pytest.raises(ValueError, match=r"\bK\b"):
        rovo.ReducedOrderObserver(PUMA, K).stream(DT)
    with pytest.raises(ValueError, match=r"\bK\b"):
        ReducedOrderObserver(PUMA, K)
    with pytest.raises(ValueError, match=r"\bK_f\b"):
        rovo.FilteredDifference(PUMA, K).stream(DT)


def test_discretisation_must_be_known():
    with pytest.raises(ValueError, match="discretisation"):
        rovo.ReducedOrderObserver(PUMA, [20.0, 20.0], discretisation="rk4").stream(DT)


def test_scalar_gain_applies_to_every_joint():
    a = run_streaming(rovo.ReducedOrderObserver(PUMA, 20.0).stream(DT), *realistic_signal(n_steps=200)[1:3])
    b = run_streaming(rovo.ReducedOrderObserver(PUMA, [20.0, 20.0]).stream(DT), *realistic_signal(n_steps=200)[1:3])
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("disc", ["euler", "zoh"])
def test_variable_dt_matches_functional_step(disc):
    rng = np.random.default_rng(7)
    dts = rng.uniform(0.002, 0.008, 400)
    t = np.concatenate(([0.0], np.cumsum(dts)))
    q, v, a = analytic_motion(t)
    tau = PUMA.inverse_dynamics(q, v, a)
    q_meas = q + SIGMA * rng.standard_normal(q.shape)
    K = [30.0, 20.0]
    obs = rovo.ReducedOrderObserver(PUMA, K, discretisation=disc).stream(0.004)
    func = ReducedOrderObserver(PUMA, K, disc)
    obs.reset(q_meas[0])
    state = func.init(q_meas[0])
    for i in range(1, len(t)):
        got = obs.update(q_meas[i], tau[i - 1], dt=dts[i - 1])
        state, (expected,) = func.step(state, q_meas[i], tau[i - 1], dts[i - 1])
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    # the default dt is used again when none is given
    got = obs.update(q_meas[-1], tau[-1])
    _, (expected,) = func.step(state, q_meas[-1], tau[-1], 0.004)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    # and the estimate tracks the true velocity on the irregular grid
    assert np.max(np.abs(np.asarray(state.x_hat) - v[-1])) < 0.2


@pytest.mark.parametrize("idx", [1, 2], ids=["filtered", "backward"])
def test_variable_dt_baselines_match_functional(idx):
    _, est = _estimators()[idx]
    func = est.estimator
    rng = np.random.default_rng(11)
    dts = rng.uniform(0.002, 0.008, 100)
    q = rng.normal(size=(101, 2))
    est.reset(q[0])
    state = func.init(q[0], np.zeros(2))
    for i in range(1, 101):
        got = est.update(q[i], dt=dts[i - 1])
        state, (expected,) = func.step(state, q[i], None, dts[i - 1])
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
