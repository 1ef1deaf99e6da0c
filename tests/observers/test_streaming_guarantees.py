"""What the streaming estimators refuse and guarantee: no silent NaN, no explicit update where it diverges.

Each case was found by hand or by fuzzing and is a regression test; the
fuzz test at the end drives every registered estimator with arbitrary input.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rovo
from rovo.observers import EXPLICIT_LIMIT, REGISTRY, get

PUMA = rovo.models.load("puma560-2dof")


def test_a_diverging_update_raises_and_keeps_the_last_good_state():
    pytest.importorskip("pinocchio")
    from rovo.models.urdf import example_robot, from_urdf

    ur5 = from_urdf(example_robot("ur5"))
    obs = rovo.ReducedOrderObserver(ur5, 10.0).stream(0.002)
    obs.reset(np.zeros(6))
    with pytest.raises(FloatingPointError, match="non-finite at update \\d+.*diverged.*last good state"):
        for i in range(1, 1000):  # q ramping at 100 rad/s, no torque: the explicit Coriolis term runs away
            obs.update(np.full(6, 100 * 0.002 * i), np.zeros(6))
    assert 10 < i < 1000
    state = obs.state
    assert np.all(np.isfinite(state.x_hat)) and np.all(np.isfinite(state.q_prev))
    np.testing.assert_array_equal(state.q_prev, np.full(6, 100 * 0.002 * (i - 1)))


@pytest.mark.parametrize("name", ["observer", "filtered-difference", "difference"])
def test_huge_finite_inputs_are_refused_before_the_state_changes(name):
    spec = get(name)
    obs = spec.stream(PUMA, dt=0.004, **{p.name: p.typical for p in spec.parameters})
    obs.reset([0.0, 0.0])
    for q, tau, argument in (([1e308, -1e308], [1.0, 1.0], "q"), ([0.0, 0.0], [1e308, 1e308], "tau_prev")):
        with pytest.raises(ValueError, match=f"^{argument} must be within"):
            obs.update(q, tau)
        np.testing.assert_array_equal(obs.state[0], [0.0, 0.0])


def test_a_subnormal_gain_with_zoh_is_finite():
    obs = rovo.ReducedOrderObserver(PUMA, 5e-324, discretisation="zoh").stream(0.004)
    obs.reset([0.0, 0.0])
    v = obs.update([0.001, 0.0], [0.0, 0.0])
    assert np.all(np.isfinite(v))


def test_euler_is_refused_at_the_limit_and_holds_just_below_it():
    """The thesis tracking loop (noise-free) with the observer's Euler update at K dt = 1.99 diverges; 1.485 holds."""
    from rovo.studies.thesis import tracking

    dt = tracking.DT
    with pytest.raises(ValueError, match=f"K \\* dt must be < {EXPLICIT_LIMIT:g}"):
        rovo.ReducedOrderObserver(PUMA, 1.99 / dt, discretisation="euler").stream(dt)
    with pytest.raises(ValueError, match="K \\* dt must be"):
        rovo.observers.ReducedOrderObserver(PUMA, [1.5 / dt, 1.0], "euler").check_dt(dt)

    def final_error(k_dt):
        gains = {**tracking.GAINS["observer"], "K": (k_dt / dt, k_dt / dt)}
        est = rovo.observers.ReducedOrderObserver(PUMA, gains["K"], "euler")
        object.__setattr__(est, "check_dt", lambda dt: None)  # run the loop the check refuses, to see why
        controller = rovo.control.ModelBasedTracking(PUMA, gains["K_p"], gains["K_d"])
        traj = rovo.sim.trajectories.quintic_test_trajectory()
        tr = rovo.simulate(PUMA, controller, est, traj, dt=dt, duration=3.0, q0=traj(0.0).q, allow_divergence=True)
        err = np.abs(tr.v_hat[0, -100:] - tr.v[0, -100:])
        return float(np.max(err)) if np.all(np.isfinite(err)) and not tr.diverged[0] else np.inf

    assert final_error(1.99) > 10.0  # rad/s: the loop is gone
    assert final_error(0.99 * EXPLICIT_LIMIT) < 0.01


def test_a_batch_of_gains_is_refused_by_a_streaming_estimator():
    model = rovo.models.load("puma560-2dof-payload")
    with pytest.raises(ValueError, match="K must be a scalar or have shape \\(2,\\)"):
        rovo.AdaptiveObserver(model, K=[[20, 20], [20, 20]], gamma=5.0).stream(0.004)
    with pytest.raises(ValueError, match="K must be a scalar or have shape \\(2,\\)"):
        rovo.ReducedOrderObserver(PUMA, [[20, 20], [20, 20]]).stream(0.004)


@pytest.mark.parametrize("disc", ["euler", "zoh"])
def test_explicit_rules_on_a_stiff_arm_are_refused_and_auto_is_not(disc):
    pytest.importorskip("pinocchio")
    from rovo.models.urdf import example_robot, from_urdf

    arm = from_urdf(example_robot("ur5"), damping=20.0)
    with pytest.raises(ValueError, match="stiff.*semi-implicit"):
        rovo.ReducedOrderObserver(arm, 10.0, discretisation=disc).stream(0.002)
    assert rovo.ReducedOrderObserver(arm, 10.0).stream(0.002).discretisation == "semi-implicit"
    assert rovo.ReducedOrderObserver(arm, 10.0, discretisation=disc, allow_stiff=True).stream(0.002).discretisation == disc


def test_the_adaptive_observer_defaults_to_auto():
    model = rovo.models.load("puma560-2dof-payload")
    obs = rovo.AdaptiveObserver(model, K=[30, 20], gamma=5.0).stream(0.004)
    assert obs.estimator.discretisation == "auto"


# -- property-based: any input gives a finite estimate or a clear exception ---------------------------

numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6), st.booleans(),
                    st.text(max_size=3), st.complex_numbers(max_magnitude=10))
samples = st.one_of(st.lists(numbers, min_size=0, max_size=4), st.text(max_size=4),
                    st.dictionaries(st.integers(0, 3), st.floats(-1, 1), max_size=3), st.none(),
                    st.lists(st.floats(-5, 5), min_size=2, max_size=2))
periods = st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True), st.booleans(), st.text(max_size=3),
                    st.floats(1e-5, 0.02))


@pytest.mark.parametrize("name", list(REGISTRY))
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(updates=st.lists(st.tuples(samples, samples, periods), min_size=1, max_size=6))
def test_any_input_gives_a_finite_estimate_or_a_clear_error(name, updates):
    spec = get(name)
    model = rovo.models.load("puma560-2dof-payload")
    obs = spec.stream(model, dt=0.004, **{p.name: p.typical for p in spec.parameters})
    obs.reset([0.1, 0.2])
    for q, tau, dt in updates:
        try:
            v = obs.update(q, tau, dt=dt)
        except (ValueError, FloatingPointError) as exc:
            assert str(exc) and "\n" not in str(exc)
            continue
        assert isinstance(v, np.ndarray) and v.shape == (2,) and np.all(np.isfinite(v))
