"""Closed-loop simulation (SPEC 0): batching, set-point regulation, the RK4 plant, saturation, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

import rovo
from rovo.control import PDGravity
from rovo.models import LinearServo, ServoParams
from rovo.observers import FilteredDifference, ReducedOrderObserver
from rovo.sim.trajectories import HeldSetPoints, Step, quintic_test_trajectory

PUMA = rovo.models.load("puma560-2dof")
SENSOR = rovo.PositionSensor(std=np.deg2rad(0.0818))


def _pd_run(seeds, duration=1.0, **kw):
    return rovo.simulate(
        PUMA,
        PDGravity(PUMA, K_p=[400.0, 150.0], K_d=[40.0, 10.0]),
        ReducedOrderObserver(PUMA, [20.0, 20.0], "euler"),
        Step(np.array([0.5, 1.0])),
        dt=0.004,
        duration=duration,
        q0=[0.0, 0.3],
        sensor=SENSOR,
        seeds=seeds,
        **kw,
    )


def test_batched_seeds_equal_single_runs():
    batch = _pd_run([0, 1, 2])
    assert batch.q.shape == (3, 251, 2)
    assert not np.allclose(batch.q_meas[0], batch.q_meas[1])  # the seeds differ
    for b, seed in enumerate([0, 1, 2]):
        single = _pd_run([seed])
        for k in ("q", "v", "q_meas", "v_hat", "tau"):
            np.testing.assert_allclose(getattr(batch, k)[b], getattr(single, k)[0], rtol=0, atol=1e-12, err_msg=k)
        np.testing.assert_allclose(batch[b].tau, single.tau, rtol=0, atol=1e-12)


def test_noise_is_reproducible_and_has_the_right_size():
    a, b = _pd_run([7]), _pd_run([7])
    np.testing.assert_array_equal(a.q_meas, b.q_meas)
    noise = (a.q_meas - a.q).ravel()
    assert np.std(noise) == pytest.approx(np.deg2rad(0.0818), rel=0.15)


def test_pd_gravity_reaches_set_point_without_noise():
    q_d = np.array([0.5, 1.0])
    trace = rovo.simulate(
        PUMA,
        PDGravity(PUMA, K_p=[400.0, 150.0], K_d=[40.0, 10.0]),
        ReducedOrderObserver(PUMA, [20.0, 20.0], "zoh"),
        Step(q_d),
        dt=0.004,
        duration=4.0,
        q0=[0.0, 0.3],
        sensor=rovo.PositionSensor(std=0.0),
    )
    np.testing.assert_allclose(trace.t[[0, -1]], [0.0, 4.0])
    assert np.max(np.abs(trace.q[0, -1] - q_d)) < 1e-4
    assert np.max(np.abs(trace.v[0, -1])) < 1e-3
    # at rest on the set point the torque is the gravity torque there
    np.testing.assert_allclose(trace.tau[0, -1], PUMA.g(q_d), atol=0.05)
    # the observer tracks the true velocity of the noise-free run
    assert np.max(np.abs(trace.v_hat[0, 50:] - trace.v[0, 50:])) < 0.05
    np.testing.assert_array_equal(trace.q_ref, np.broadcast_to(q_d, trace.q_ref.shape))


def test_rk4_plant_servo_constant_torque_closed_form():
    m, b, u = 1.166, 4.54, 7.5
    plant = rovo.RK4Plant(LinearServo(ServoParams(m=m, b=b)), substeps=8)
    q, v = np.array([0.2]), np.array([-0.5])
    dt, n = 0.01, 300
    qs, vs = [q], [v]
    for _ in range(n):
        q, v = plant.advance(q, v, np.array([u]), dt)
        qs.append(q)
        vs.append(v)
    t = np.arange(n + 1) * dt
    v_inf = u / b
    v_exact = v_inf + (-0.5 - v_inf) * np.exp(-b * t / m)
    q_exact = 0.2 + v_inf * t + (-0.5 - v_inf) * (m / b) * (1 - np.exp(-b * t / m))
    np.testing.assert_allclose(np.array(vs)[:, 0], v_exact, rtol=0, atol=1e-10)
    np.testing.assert_allclose(np.array(qs)[:, 0], q_exact, rtol=0, atol=1e-10)


def test_rk4_plant_takes_more_steps_where_the_friction_is_stiff():
    """A servo with b/m = 10,000 1/s at 4 ms: 8 sub-steps (h b/m = 5) would diverge; the plant takes 40, and tracks the closed form."""
    m, b, u = 0.005, 50.0, 7.5
    plant = rovo.RK4Plant(LinearServo(ServoParams(m=m, b=b)), substeps=8)
    dt = 0.004
    assert plant.steps(dt) == 40 and rovo.RK4Plant(LinearServo(ServoParams(m=1.0, b=10.0))).steps(dt) == 8
    q, v = np.array([0.0]), np.array([2.0])
    for _ in range(100):
        q, v = plant.advance(q, v, np.array([u]), dt)
    t = 100 * dt
    v_inf = u / b
    np.testing.assert_allclose(v, v_inf + (2.0 - v_inf) * np.exp(-b * t / m), rtol=0, atol=1e-9)
    np.testing.assert_allclose(q, v_inf * t + (2.0 - v_inf) * (m / b) * (1 - np.exp(-b * t / m)), rtol=0, atol=1e-9)


def test_rk4_plant_is_fourth_order():
    """Halving the sub-step cuts the error ~16x (checked against the servo's closed form)."""
    m, b, u = 1.0, 10.0, 3.0
    model = LinearServo(ServoParams(m=m, b=b))
    dt = 0.1
    v_exact = u / b + (0.0 - u / b) * math.exp(-b * dt / m)
    errs = []
    for sub in (4, 8, 16):
        _, v = rovo.RK4Plant(model, substeps=sub).advance(np.array([0.0]), np.array([0.0]), np.array([u]), dt)
        errs.append(abs(v[0] - v_exact))
    assert 12 < errs[0] / errs[1] < 20 and 12 < errs[1] / errs[2] < 20


def test_simulate_with_servo_open_loop_matches_closed_form():
    """A constant-torque 'controller' on the servo: the trace follows m q'' + b q' = u exactly."""
    m, b, u = 1.166, 4.54, 2.0
    servo = LinearServo(ServoParams(m=m, b=b))
    trace = rovo.simulate(
        servo,
        lambda q_n, v_hat, ref: np.full_like(q_n, u),
        ReducedOrderObserver(servo, [30.0], "zoh"),
        Step(np.array([0.0])),
        dt=0.005,
        duration=2.0,
        q0=[0.0],
    )
    t = trace.t
    v_exact = (u / b) * (1 - np.exp(-b * t / m))
    np.testing.assert_allclose(trace.v[0, :, 0], v_exact, atol=1e-10)
    np.testing.assert_allclose(trace.tau[0, :, 0], u)


def test_saturate_keeps_torque_within_limits():
    kw = dict(dt=0.004, duration=1.0, q0=[-1.0, -1.0], sensor=SENSOR, seeds=[0])
    big = PDGravity(PUMA, K_p=[3000.0, 1500.0], K_d=[100.0, 30.0])
    est = ReducedOrderObserver(PUMA, [20.0, 20.0], "zoh")
    free = rovo.simulate(PUMA, big, est, Step(np.array([1.0, 1.5])), **kw)
    assert np.any(np.abs(free.tau) > PUMA.tau_max)  # the limits would be exceeded
    sat = rovo.simulate(PUMA, big, est, Step(np.array([1.0, 1.5])), saturate=True, **kw)
    assert np.all(np.abs(sat.tau) <= PUMA.tau_max)
    assert np.any(np.isclose(np.abs(sat.tau), PUMA.tau_max))  # and are reached


@pytest.mark.parametrize("q0", [[0.0], [0.0, 0.0, 0.0], [np.nan, 0.0]])
def test_q0_validated(q0):
    with pytest.raises(ValueError, match=r"\bq0\b"):
        rovo.simulate(
            PUMA,
            PDGravity(PUMA, K_p=[400.0, 150.0], K_d=[40.0, 10.0]),
            ReducedOrderObserver(PUMA, [20.0, 20.0]),
            Step(np.array([0.5, 1.0])),
            dt=0.004,
            duration=0.1,
            q0=q0,
        )


@pytest.mark.parametrize("arg, value", [("dt", 0.0), ("dt", -1.0), ("duration", 0.0)])
def test_dt_and_duration_validated(arg, value):
    kw = dict(dt=0.004, duration=0.1)
    kw[arg] = value
    with pytest.raises(ValueError, match=rf"\b{arg}\b"):
        rovo.simulate(
            PUMA,
            PDGravity(PUMA, K_p=[400.0, 150.0], K_d=[40.0, 10.0]),
            ReducedOrderObserver(PUMA, [20.0, 20.0]),
            Step(np.array([0.5, 1.0])),
            q0=[0.0, 0.0],
            **kw,
        )


def test_held_reference_is_what_the_controller_sees():
    """With HeldSetPoints the controller gets the 12 ms held trajectory; the trace keeps the true one."""
    seen = []

    def controller(q_n, v_hat, ref):
        seen.append(np.array(ref.q))
        return PUMA.g(q_n)

    traj = quintic_test_trajectory()
    trace = rovo.simulate(
        PUMA,
        controller,
        FilteredDifference(PUMA, [30.0, 20.0]),
        traj,
        dt=0.004,
        duration=0.5,
        q0=np.deg2rad([90.0, 0.0]),
        reference=HeldSetPoints(traj),
    )
    seen = np.array(seen)
    k = np.arange(len(trace.t)) // 3  # 12 ms = 3 samples of 4 ms
    np.testing.assert_allclose(seen, traj(k * 0.012).q, atol=1e-15)
    np.testing.assert_allclose(trace.q_ref, traj(trace.t).q, atol=1e-15)
