"""Linear full-order (1.3) and reduced-order (1.9) observers of the servo (SPEC 1.1, 2.4, 6 `servo`).

Poles and gains are checked against python-control and against closed forms
derived here by hand; the discrete observers against exp(p dt), an exact
servo solution written out in this file, the thesis's printed recursions
and the streaming/functional twin contract.
"""

from __future__ import annotations

import math

import control
from dataclasses import replace

import numpy as np
import pytest

import rovo
from rovo.control import PDGravity
from rovo.studies import REGISTRY
from rovo.studies.thesis import servo as servo_experiment
from rovo.models import LinearServo, ServoParams
from rovo.observers import (
    LinearFullOrderObserver,
    LinearReducedOrderObserver,
    ReducedOrderObserver,
    full_order_gains,
    full_order_poles,
    reduced_order_gain,
    reduced_order_pole,
)
from rovo.observers.linear_servo import full_order_error_matrix, reduced_order_error_matrix, sampled_plant
from rovo.sim.trajectories import Step

SERVOS = [LinearServo(), LinearServo(ServoParams(m=0.7, b=2.0))]
SERVO_IDS = ["puma-joint2", "m0.7-b2"]
C = np.array([[1.0, 0.0]])
POLE_SETS = [[-20.0, -20.0], [-5.0, -30.0], [-10.0 + 6.0j, -10.0 - 6.0j], [-1.0, -2.0]]


def ratio(model) -> float:
    """a = b/m."""
    return model.params.b / model.params.m


def closed_form_full_poles(model, l) -> np.ndarray:
    """Roots of s^2 + (a + l1) s + (a l1 + l2), the characteristic polynomial of A - lc = [[-l1, 1], [-l2, -a]]."""
    a = ratio(model)
    return np.sort_complex(np.roots([1.0, a + l[0], a * l[0] + l[1]]))


def servo_exact_step(q, v, u, dt, model):
    """Exact solution of m q'' + b q' = u over dt with u constant (independent of rovo and scipy)."""
    a = ratio(model)
    v_inf = u / model.params.b
    decay = math.exp(-a * dt)
    return q + v_inf * dt + (v - v_inf) * (1.0 - decay) / a, v_inf + (v - v_inf) * decay


def exact_run(model, n_steps, dt, v0=0.0, torque=lambda t: 3.0 * math.sin(2 * math.pi * 0.7 * t) + 1.0):
    """Samples of the servo under a held torque: t, q, v, u (u[i] held from t[i] to t[i+1])."""
    t = np.arange(n_steps + 1) * dt
    q, v, u = np.zeros(n_steps + 1), np.zeros(n_steps + 1), np.array([torque(ti) for ti in t])
    v[0] = v0
    for i in range(n_steps):
        q[i + 1], v[i + 1] = servo_exact_step(q[i], v[i], u[i], dt, model)
    return t, q, v, u


def run_functional(est, q, u, dt, v0):
    """Estimates over a log; q, u shaped (N, ..., 1); dt a float or one per interval."""
    dts = np.broadcast_to(dt, (len(q) - 1,))
    state = est.init(q[0], v0)
    out = [np.broadcast_to(np.asarray(v0, dtype=float), q[0].shape).copy()]
    for i in range(1, len(q)):
        state, (v_hat,) = est.step(state, q[i], u[i - 1], float(dts[i - 1]))
        out.append(v_hat)
    return np.array(out)


def run_streaming(obs, q, u, v0, dts=None, **reset):
    out = [obs.reset(q[0], v0, **reset)]
    for i in range(1, len(q)):
        out.append(obs.update(q[i], u[i - 1], dt=None if dts is None else dts[i - 1]))
    return np.array(out)


# ----------------------------------------------------------------------------- continuous design


@pytest.mark.parametrize("model", SERVOS, ids=SERVO_IDS)
@pytest.mark.parametrize("poles", POLE_SETS, ids=["repeated", "distinct", "complex", "slow"])
def test_full_order_gains_against_control_acker_and_closed_form(model, poles):
    l = full_order_gains(model, poles)
    np.testing.assert_allclose(l, np.ravel(control.acker(model.A.T, C.T, poles)), rtol=1e-10)
    a = ratio(model)
    p1, p2 = poles
    l1 = (-(p1 + p2) - a).real
    np.testing.assert_allclose(l, [l1, (p1 * p2).real - a * l1], rtol=1e-12)
    if poles[0] != poles[1]:  # control.place (like scipy's place_poles) rejects a repeated pole of a single output
        np.testing.assert_allclose(l, np.ravel(control.place(model.A.T, C.T, poles)), rtol=1e-8)


@pytest.mark.parametrize("model", SERVOS, ids=SERVO_IDS)
@pytest.mark.parametrize("l", [[36.1, 259.4], [10.0, 5.0], [0.5, 40.0], [3.0, 0.1]])
def test_full_order_poles_against_control_ss_and_closed_form(model, l):
    E = full_order_error_matrix(model, l)
    np.testing.assert_allclose(E, [[-l[0], 1.0], [-l[1], -ratio(model)]], rtol=0, atol=1e-15)
    ours = np.sort_complex(full_order_poles(model, l))
    sys = control.ss(E, np.zeros((2, 1)), C, 0)
    np.testing.assert_allclose(ours, np.sort_complex(sys.poles()), rtol=1e-7)
    np.testing.assert_allclose(ours, closed_form_full_poles(model, l), rtol=1e-7)


@pytest.mark.parametrize("model", SERVOS, ids=SERVO_IDS)
@pytest.mark.parametrize("l_r", [16.1, 0.0, 100.0, -1.0])
def test_reduced_order_pole_and_gain(model, l_r):
    a = ratio(model)
    assert reduced_order_pole(model, l_r) == pytest.approx(-(a + l_r), rel=1e-14)
    E = reduced_order_error_matrix(model, l_r)
    assert control.ss(E, [[0.0]], [[1.0]], 0).poles()[0].real == pytest.approx(-(a + l_r), rel=1e-12)
    pole = -(a + l_r)
    assert reduced_order_gain(model, pole) == pytest.approx(l_r, abs=1e-12)
    # Ackermann on the one-state partition (A_r = -a, c_r = 1) gives the same gain
    assert float(np.ravel(control.acker([[-a]], [[1.0]], [pole]))[0]) == pytest.approx(l_r, abs=1e-12)


def test_unstable_or_misshapen_gains_are_rejected():
    model = SERVOS[0]
    with pytest.raises(ValueError, match="left half-plane"):
        LinearFullOrderObserver(model, [-10.0, 1.0])
    with pytest.raises(ValueError, match="left half-plane"):
        LinearReducedOrderObserver(model, -ratio(model) - 0.1)
    with pytest.raises(ValueError, match="l must have shape"):
        LinearFullOrderObserver(model, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="l_r must be one number"):
        LinearReducedOrderObserver(model, [1.0, 2.0])
    with pytest.raises(ValueError, match="conjugate pairs"):
        full_order_gains(model, [-1.0 + 1j, -2.0])
    with pytest.raises(ValueError, match="model must be the linear servo"):
        LinearReducedOrderObserver(rovo.models.load("puma560-2dof"), 10.0)
    with pytest.raises(ValueError, match="discretisation"):
        LinearReducedOrderObserver(model, 10.0, "rk4")
    # gain arguments of one entry are accepted (the servo has one joint)
    assert LinearReducedOrderObserver(model, [10.0]).l_r == 10.0


# ----------------------------------------------------------------------------- discrete form


@pytest.mark.parametrize("dt", [0.004, 0.00025, 0.02])
def test_sampled_plant_equals_control_c2d(dt):
    model = SERVOS[1]
    Ad, Bd = sampled_plant(model, dt)
    ref = control.c2d(control.ss(model.A, model.B, C, 0), dt, method="zoh")
    np.testing.assert_allclose(Ad, ref.A, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(Bd, ref.B, rtol=1e-12, atol=1e-18)


@pytest.mark.parametrize("model", SERVOS, ids=SERVO_IDS)
@pytest.mark.parametrize("poles", POLE_SETS, ids=["repeated", "distinct", "complex", "slow"])
@pytest.mark.parametrize("dt", [0.004, 0.001, 0.05])
def test_discrete_full_order_poles_are_exp_of_continuous_poles(model, poles, dt):
    obs = LinearFullOrderObserver.from_poles(model, poles)
    z = np.exp(np.asarray(poles) * dt)
    Phi = obs.error_matrix(dt)
    # characteristic polynomials agree (robust for the repeated pole, whose eigenvalues are ill-conditioned)
    np.testing.assert_allclose(np.poly(Phi), np.poly(z).real, rtol=0, atol=1e-12)
    if poles[0] != poles[1]:
        np.testing.assert_allclose(np.sort_complex(obs.discrete_poles(dt)), np.sort_complex(z), rtol=1e-9)
    # the discrete gain is the observer gain of the ZOH-sampled plant (control.acker on c2d)
    sampled = control.c2d(control.ss(model.A, model.B, C, 0), dt, method="zoh")
    _, _, gamma_y = obs.coefficients(dt)
    np.testing.assert_allclose(gamma_y, np.ravel(control.acker(sampled.A.T, C.T, z)), rtol=1e-8)
    np.testing.assert_allclose(Phi, sampled.A - np.outer(gamma_y, C), rtol=0, atol=1e-12)
    # Euler: the thesis's I + dt (A - lc), poles 1 + p dt
    euler = LinearFullOrderObserver(model, obs.l, "euler")
    np.testing.assert_allclose(euler.error_matrix(dt), np.eye(2) + dt * full_order_error_matrix(model, obs.l), atol=1e-15)


@pytest.mark.parametrize("model", SERVOS, ids=SERVO_IDS)
@pytest.mark.parametrize("pole", [-20.0, -3.0, -400.0])
@pytest.mark.parametrize("dt", [0.004, 0.00025, 0.1])
def test_discrete_reduced_order_pole_is_exp_of_continuous_pole(model, pole, dt):
    obs = LinearReducedOrderObserver.from_pole(model, pole)
    assert obs.pole == pytest.approx(pole, rel=1e-14)
    assert obs.discrete_pole(dt) == pytest.approx(math.exp(pole * dt), rel=1e-12)
    euler = LinearReducedOrderObserver.from_pole(model, pole, "euler")
    assert euler.discrete_pole(dt) == pytest.approx(1.0 + pole * dt, rel=1e-12, abs=1e-15)


# ----------------------------------------------------------------------------- error responses


LAM = 20.0
DT = 0.004


@pytest.mark.parametrize("model", SERVOS, ids=SERVO_IDS)
def test_reduced_order_error_is_first_order_exponential(model):
    """Exact positions: x~(i) = x~(0) e^{-lam i dt} at the samples, monotone, no overshoot."""
    n = 400
    t, q, v, u = exact_run(model, n, DT, v0=0.3)
    eps = 0.1  # rad/s
    v_hat = run_functional(LinearReducedOrderObserver.from_pole(model, -LAM), q, u, DT, v[0] - eps)
    err = v - v_hat
    np.testing.assert_allclose(err, eps * np.exp(-LAM * t), rtol=1e-9, atol=1e-13)
    assert np.all(err > -1e-13) and np.all(np.diff(err) < 1e-13)  # to rounding once it is ~1e-15
    # the thesis's Euler recursion: e^{-lam t} only to within its O(dt) discretisation error, which on a
    # moving plant leaves a bias (here ~4e-3 rad/s at 4 ms) that shrinks in proportion to dt
    gaps = []
    for dt in (DT, DT / 4):
        t_e, q_e, v_e, u_e = exact_run(model, int(round(1.6 / dt)), dt, v0=0.3)
        err_e = v_e - run_functional(LinearReducedOrderObserver.from_pole(model, -LAM, "euler"), q_e, u_e, dt, v_e[0] - eps)
        gaps.append(np.max(np.abs(err_e - eps * np.exp(-LAM * t_e))))
    assert gaps[0] < 0.1 * eps
    assert gaps[1] == pytest.approx(gaps[0] / 4, rel=0.1)


@pytest.mark.parametrize("model", SERVOS, ids=SERVO_IDS)
def test_full_order_repeated_pole_error_is_second_order_and_overshoots(model):
    """Both poles at -lam: x~_2(t) = (eps + ((lam - a) eps - (lam - a)^2 delta) t) e^{-lam t}.

    Derived by hand: l = (2 lam - a, (lam - a)^2); x~_2 solves x'' + 2 lam x' + lam^2 x = 0 with
    x(0) = eps and x'(0) = -l2 delta - a eps.
    """
    a = ratio(model)
    n, dt = 2000, 0.00025
    t, q, v, u = exact_run(model, n, dt)
    obs = LinearFullOrderObserver.from_poles(model, [-LAM, -LAM])
    np.testing.assert_allclose(obs.l, [2 * LAM - a, (LAM - a) ** 2], rtol=1e-12)

    def theory(delta, eps):
        return (eps + ((LAM - a) * eps - (LAM - a) ** 2 * delta) * t) * np.exp(-LAM * t)

    eps = 0.1
    for delta in (0.0, 0.02):
        err = v - run_functional(replace(obs, position_offset=delta), q, u, dt, v[0] - eps)
        # exactly the sampled error dynamics ...
        e = np.array([delta, eps])
        Phi = obs.error_matrix(dt)
        sampled = [e[1]]
        for _ in range(n):
            e = Phi @ e
            sampled.append(e[1])
        np.testing.assert_allclose(err, sampled, rtol=0, atol=1e-12)
        # ... which follows the continuous second-order error to O(dt)
        assert np.max(np.abs(err - theory(delta, eps))) < 0.01 * eps
        if delta == 0.0:  # (1 + (lam - a) t) eps e^{-lam t}: keeps its sign, slower than e^{-lam t}
            assert np.all(err > 0)
            assert np.all(err[1:] >= eps * np.exp(-LAM * t[1:]))
        else:  # delta > eps / (lam - a): crosses zero and overshoots
            assert delta > eps / (LAM - a)
            t_min = 1.0 / LAM + eps / ((LAM - a) ** 2 * delta - (LAM - a) * eps)
            assert np.min(err) < -0.1 * eps
            assert np.min(err) == pytest.approx(np.min(theory(delta, eps)), rel=0.02)
            assert t[np.argmin(err)] == pytest.approx(t_min, abs=2 * dt)


def test_euler_full_order_is_the_printed_recursion():
    model = SERVOS[1]
    l = np.array([12.0, 30.0])
    x_prev, y_prev, u_prev, dt = np.array([0.2, -0.4]), 0.25, 1.7, 0.003
    obs = LinearFullOrderObserver(model, l, discretisation="euler").stream(dt)
    obs.reset([y_prev], [x_prev[1]], q_hat0=[x_prev[0]])
    v_hat = obs.update([0.26], [u_prev])
    A, b = model.A, model.B[:, 0]
    expected = (np.eye(2) + dt * (A - np.outer(l, C))) @ x_prev + dt * (b * u_prev + l * y_prev)  # (1.3), discrete
    np.testing.assert_allclose(obs.position_estimate, expected[:1], rtol=1e-14)
    np.testing.assert_allclose(v_hat, expected[1:], rtol=1e-14)


def test_euler_reduced_order_is_the_printed_recursion_and_the_3_4_observer():
    model = SERVOS[0]
    l_r, dt, n = 16.0, DT, 3000
    rng = np.random.default_rng(4)
    t, q, v, u = exact_run(model, n, dt)
    q = q + np.deg2rad(0.0818) * rng.standard_normal(q.shape)
    ours = run_functional(LinearReducedOrderObserver(model, l_r, "euler"), q[:, None], u[:, None], dt, [0.05])
    # x_r(i) = [1 + dt(c/m - l_r)] x_r(i-1) + l_r [q(i) - q(i-1)] + dt/m u(i-1), c = -b (Example 1.2)
    c_m, inv_m = -model.params.b / model.params.m, 1.0 / model.params.m
    x = [0.05]
    for i in range(1, n + 1):
        x.append((1 + dt * (c_m - l_r)) * x[-1] + l_r * (q[i] - q[i - 1]) + dt * inv_m * u[i - 1])
    np.testing.assert_allclose(ours[:, 0], x, rtol=0, atol=1e-12)
    # for the servo (1.9) is the reduced-order observer (3.2) with K = l_r; their Euler forms coincide
    other = run_functional(ReducedOrderObserver(model, [l_r], "euler"), q[:, None], u[:, None], dt, [0.05])
    np.testing.assert_allclose(ours, other, rtol=0, atol=1e-12)


def test_euler_unstable_period_is_rejected():
    model = SERVOS[0]
    with pytest.raises(ValueError, match="unstable at dt"):
        LinearReducedOrderObserver.from_pole(model, -600.0, discretisation="euler").stream(0.004)
    with pytest.raises(ValueError, match="unstable at dt"):
        LinearFullOrderObserver.from_poles(model, [-300.0, -300.0], discretisation="euler").stream(0.01)
    LinearReducedOrderObserver.from_pole(model, -600.0).stream(0.004)  # zoh is stable for every pole


# ----------------------------------------------------------------------------- streaming contract


def noisy_log(model, n=5000, dt=DT, seed=0):
    t, q, v, u = exact_run(model, n, dt, torque=lambda s: 4.0 * math.sin(2 * math.pi * 0.9 * s) + 2.0 * math.cos(5.0 * s))
    q_meas = q + np.deg2rad(0.0818) * np.random.default_rng(seed).standard_normal(q.shape)
    return t, q_meas[:, None], v, u[:, None]


@pytest.mark.parametrize("disc", ["zoh", "euler"])
@pytest.mark.parametrize("kind", ["full", "reduced"])
def test_streaming_equals_functional(kind, disc):
    model = SERVOS[0]
    t, q, v, u = noisy_log(model)
    if kind == "full":
        func = replace(LinearFullOrderObserver.from_poles(model, [-20, -25], disc), position_offset=0.01)
        stream, init = LinearFullOrderObserver.from_poles(model, [-20, -25], discretisation=disc).stream(DT), {"q_hat0": q[0] - 0.01}
    else:
        func, stream, init = LinearReducedOrderObserver.from_pole(model, -20, disc), LinearReducedOrderObserver.from_pole(model, -20, discretisation=disc).stream(DT), {}
    a = run_streaming(stream, q, u, [0.1], **init)
    b = run_functional(func, q, u, DT, [0.1])
    assert a.shape == (5001, 1)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    # a working estimator: after the transient the error is noise-sized
    assert np.sqrt(np.mean((a[500:, 0] - v[500:]) ** 2)) < np.deg2rad(3.0)


@pytest.mark.parametrize("kind", ["full", "reduced"])
def test_variable_period_log_loop(kind):
    """A log with jittered timestamps, as `rovo estimate` runs it: update(q, tau_prev, dt=t_i - t_(i-1))."""
    model = SERVOS[1]
    rng = np.random.default_rng(7)
    dts = DT * (1.0 + 0.3 * rng.uniform(-1, 1, 400))  # every period new: ZOH coefficients per update
    q, v, u = [0.0], [0.0], 2.0 * np.sin(np.cumsum(np.r_[0.0, dts]))
    for i, dt in enumerate(dts):
        qi, vi = servo_exact_step(q[-1], v[-1], u[i], dt, model)
        q.append(qi)
        v.append(vi)
    q, v, u = np.array(q)[:, None], np.array(v), u[:, None]
    make = (lambda: LinearFullOrderObserver.from_poles(model, [-15, -15]).stream(DT)) if kind == "full" else (lambda: LinearReducedOrderObserver.from_pole(model, -15).stream(DT))
    a = run_streaming(make(), q, u, [0.2], dts=dts)
    b = run_functional(make().estimator, q, u, dts, [0.2])
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    # exact positions and the plant = the model: the estimate converges to the truth with a varying period too
    np.testing.assert_allclose(a[-50:, 0], v[-50:], rtol=0, atol=1e-7)


@pytest.mark.parametrize("kind", ["full", "reduced"])
def test_batched_functional_equals_single_streams(kind):
    model = SERVOS[0]
    logs = [noisy_log(model, n=1500, seed=s) for s in range(3)]
    q_b = np.stack([lg[1] for lg in logs], 1)  # (N, B, 1)
    u_b = np.stack([lg[3] for lg in logs], 1)
    v0 = np.array([[0.0], [0.3], [-0.2]])
    func = LinearFullOrderObserver.from_poles(model, [-20, -20]) if kind == "full" else LinearReducedOrderObserver.from_pole(model, -20)
    batched = run_functional(func, q_b, u_b, DT, v0)
    for b in range(3):
        stream = LinearFullOrderObserver(model, func.l).stream(DT) if kind == "full" else LinearReducedOrderObserver(model, func.l_r).stream(DT)
        np.testing.assert_allclose(batched[:, b], run_streaming(stream, q_b[:, b], u_b[:, b], v0[b]), rtol=0, atol=1e-12)


def test_streaming_validation():
    obs = LinearReducedOrderObserver.from_pole(SERVOS[0], -20.0).stream(DT)
    with pytest.raises(RuntimeError, match="reset"):
        obs.update([0.0], [1.0])
    obs.reset([0.0])
    with pytest.raises(ValueError, match="tau_prev is required"):
        obs.update([0.0])
    with pytest.raises(ValueError, match="one per joint"):
        obs.update([0.0, 1.0], [1.0])
    with pytest.raises(ValueError, match="finite"):
        obs.update([float("nan")], [1.0])
    with pytest.raises(ValueError, match="dt"):
        obs.update([0.0], [1.0], dt=0.0)
    full = LinearFullOrderObserver.from_poles(SERVOS[0], [-20.0, -20.0]).stream(DT)
    with pytest.raises(RuntimeError, match="reset"):
        full.position_estimate
    with pytest.raises(ValueError, match="q_hat0"):
        full.reset([0.0], q_hat0=[np.inf])
    full.reset([0.1], q_hat0=[0.05])
    np.testing.assert_array_equal(full.position_estimate, [0.05])


@pytest.mark.parametrize("make", [lambda m: LinearFullOrderObserver.from_poles(m, [-30, -30]), lambda m: LinearReducedOrderObserver.from_pole(m, -30)], ids=["full", "reduced"])
def test_observers_close_a_pd_loop_in_simulate(make):
    model = SERVOS[0]
    trace = rovo.simulate(model, PDGravity(model, [100.0], [15.0]), make(model), Step(np.array([1.0])),
                          dt=DT, duration=3.0, q0=[0.0], v_hat0=[0.5])
    assert abs(trace.q[0, -1, 0] - 1.0) < 1e-3
    assert np.max(np.abs(trace.v_hat[0, 400:, 0] - trace.v[0, 400:, 0])) < 1e-6  # 0.5 e^{-48} + RK4 error


# ----------------------------------------------------------------------------- the `servo` experiment


@pytest.fixture(scope="module")
def servo_result():
    return servo_experiment.run([0])


def test_servo_experiment_reduced_order_has_no_overshoot_full_order_has(servo_result):
    r = servo_result
    assert "servo" in REGISTRY
    over = {m: r.metrics[m]["vel_est_overshoot_deg_s"][0, 0] for m in ("full-order", "full-order-no-position-error", "reduced-order")}
    assert over["reduced-order"] < 1e-6
    assert over["full-order"] > 0.2 * servo_experiment.VELOCITY_ERROR_DEG_S
    assert over["full-order-no-position-error"] < 1e-6
    settle = {m: r.metrics[m]["vel_est_settling_time_s"][0, 0] for m in over}
    # first order: 2 % settling of e^{-lam t} is ln(50)/lam, to one sample
    assert settle["reduced-order"] == pytest.approx(math.log(50) / -servo_experiment.POLE, abs=servo_experiment.DT)
    assert settle["reduced-order"] < settle["full-order-no-position-error"] < settle["full-order"]
    assert r.metrics["reduced-order"]["vel_est_dev_continuous_deg_s"][0, 0] < 1e-8
    assert r.metrics["full-order"]["vel_est_dev_continuous_deg_s"][0, 0] < 0.05 * servo_experiment.VELOCITY_ERROR_DEG_S
    assert "reduced-order observer's error has no overshoot" in r.findings[0]
    assert "the full-order observer's" in r.findings[0] and "an overshoot of" in r.findings[0]
    # noise: the reduced-order observer carries about l_r * sigma of it
    l_r = -servo_experiment.POLE - ratio(LinearServo())
    rms_r = r.metrics["reduced-order-noisy"]["vel_est_rms_deg_s"][0, 0]
    assert rms_r == pytest.approx(l_r * servo_experiment.NOISE_STD_DEG, rel=0.15)
    assert rms_r > r.metrics["full-order-noisy"]["vel_est_rms_deg_s"][0, 0]


def test_servo_experiment_json_and_figures(servo_result):
    payload = servo_result.to_json()
    assert payload["experiment"] == "servo"
    assert set(payload["methods"]) == {"full-order", "full-order-no-position-error", "reduced-order", "full-order-noisy", "reduced-order-noisy"}
    assert all(len(v) == 1 for m in payload["methods"].values() for v in m.values())
    for spec in servo_result.figures:
        fig = spec.draw(servo_result)
        assert len(fig.axes) == 2
