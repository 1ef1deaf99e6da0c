"""Chapter 4: the payload model, the adaptive observer and observer-controller, Slotine–Li, the noise study."""

from __future__ import annotations

import numpy as np
import pytest

import rovo
from rovo.control import AdaptiveTracking, ModelBasedTracking
from rovo.studies.thesis import adaptive
from rovo.observers import AdaptiveObserver, ParameterAdaptation, SlotineLiAdaptation
from rovo.sim.trajectories import HeldSetPoints, quintic_test_trajectory
from support.adaptive import moving_log, stream_against_functional

deg = np.deg2rad
P = dict(a1=6.33, a2=0.14, a3=0.11, a4=27.6, a5=31.9, a6=3.30, a7=0.94, a8=4.54, a9=1.25,
         p1=0.37, p2=0.18, p3=0.18, p4=4.23, p5=4.15)


@pytest.fixture(scope="module")
def model():
    return rovo.models.load("puma560-2dof-payload")


def printed_regressors(q, x, xd):
    """Y_k (2 x 8) and Y_u (2 x 1) of 4.4.1 as printed, with row 1 column 5 read as c1 (a5 multiplies c1)."""
    c1, c2, s2, c12 = np.cos(q[0]), np.cos(q[1]), np.sin(q[1]), np.cos(q[0] + q[1])
    Yk = np.array([
        [xd[0], 2 * c2 * xd[0] + c2 * xd[1] - 2 * s2 * x[0] * x[1] - s2 * x[1] ** 2, xd[1], x[0], c1, c12, 0, 0],
        [0, c2 * xd[0] + s2 * x[0] ** 2, xd[0], 0, 0, c12, xd[1], x[1]],
    ])
    p = P
    Yu = np.array([
        [(p["p1"] + 2 * p["p2"] * c2) * xd[0] + (p["p3"] + p["p2"] * c2) * xd[1] - 2 * p["p2"] * s2 * x[0] * x[1]
         - p["p2"] * s2 * x[1] ** 2 + p["p4"] * c1 + p["p5"] * c12],
        [(p["p3"] + p["p2"] * c2) * xd[0] + p["p3"] * xd[1] + p["p2"] * s2 * x[0] ** 2 + p["p5"] * c12],
    ])
    return Yk, Yu


def test_payload_model_regressors_equal_the_printed_ones(model):
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, x, xd = rng.uniform(-3, 3, (3, 2))
        Yk, Yu = model.split_regressor(q, x, xd)
        Yk_p, Yu_p = printed_regressors(q, x, xd)
        np.testing.assert_allclose(Yk, Yk_p, atol=1e-12)
        np.testing.assert_allclose(Yu, Yu_p, atol=1e-12)
        a_k = np.array([P[f"a{k}"] for k in range(1, 9)])
        np.testing.assert_allclose(Yk @ a_k + Yu[:, 0] * P["a9"], model.inverse_dynamics(q, x, xd), atol=1e-10)


def test_payload_model_agrees_with_3_5_1_to_a_few_percent(model):
    other = rovo.models.load("puma560-2dof")
    q = np.random.default_rng(2).uniform(-3, 3, (200, 2))
    scale = np.abs(other.H(q)).max()
    assert np.abs(model.H(q) - other.H(q)).max() / scale < 0.025
    assert np.abs(model.g(q) - other.g(q)).max() / np.abs(other.g(q)).max() < 0.025
    assert model.unknown == ("a9",)


@pytest.mark.parametrize("law, discretisation", [("decorrelated", "euler"), ("euler", "auto")])
def test_streaming_adaptive_observer_equals_functional_form(model, law, discretisation):
    """The one-sample path on floats is the functional (array) step, to rounding, on a noisy log."""
    rng = np.random.default_rng(3)
    dt, n = 0.004, 3000
    t = np.arange(n) * dt
    q = np.column_stack([np.sin(t), 0.5 * np.cos(2 * t)]) + 1e-3 * rng.standard_normal((n, 2))
    tau = np.column_stack([30 + 5 * np.sin(3 * t), 5 * np.cos(t)])
    stream_against_functional(model, [30, 20], 5.0, q, tau, np.full(n, dt), bounds=(0.0, 5.0), law=law,
                              discretisation=discretisation, v0=[0.1, -0.1])


def test_streaming_adaptive_observer_with_five_unknowns_and_rejected_updates():
    """The two-link arm with its five lumped parameters unknown: a gain that makes the projection reject some updates."""
    arm = rovo.models.load("two-link-point-mass")
    q, tau = moving_log(arm, 1500, 0.004, 1e-3)
    a0 = 0.5 * arm.theta[arm.parameterisation.unknown_index]
    assert stream_against_functional(arm, [30, 20], 10.0, q, tau, np.full(1500, 0.004), a0=a0) > 0


def test_streaming_adaptive_observer_across_a_period_that_needs_the_stiff_update(model):
    """A long period (semi-implicit there) between short ones (ZOH): the rule switches on the float path, seamlessly."""
    n = 600
    dts = np.where(np.arange(n) % 50 == 25, 0.15, 0.004)
    obs = rovo.AdaptiveObserver(model, [30, 20], 5.0).stream(0.004)
    assert (obs.estimator.resolved(0.15), obs.estimator.resolved(0.004)) == ("semi-implicit", "zoh")
    q, tau = moving_log(model, n, 0.004, 1e-3)
    stream_against_functional(model, [30, 20], 5.0, q, tau, dts, bounds=(0.0, 5.0))


def test_streaming_adaptive_observer_semi_implicit_equals_functional_form(model):
    """The semi-implicit rule on floats (the closed-form damped solve of the estimated model, the PUMA's viscous friction
    taken at the new estimate) is the functional step."""
    q, tau = moving_log(model, 1200, 0.004, 1e-3)
    stream_against_functional(model, [30, 20], 5.0, q, tau, np.full(1200, 0.004), bounds=(0.0, 5.0),
                              discretisation="semi-implicit")


def test_observer_controller_euler_law_is_the_derived_discrete_form(model):
    """One step of the "euler" law equals the discrete form of (4.12) written out here."""
    traj = quintic_test_trajectory()
    est = AdaptiveObserver(model, [30, 20], 5.0, discretisation="euler", law="euler", reference=traj)
    dt = 0.004
    q1, x1, a1 = np.array([1.2, 0.3]), np.array([0.2, -0.1]), np.array([0.7])
    state = est.init(q1, x1)._replace(a_hat=a1, t_prev=np.array(0.5))
    q2, tau = np.array([1.201, 0.299]), np.array([40.0, 6.0])
    _, out = est.step(state, q2, tau, dt)
    theta = model.parameterisation.with_unknown(a1)
    psi = model.with_theta(theta).fdyn(q1, x1, tau)
    ref = traj(0.5)
    q_err = q1 - ref.q
    x_r, xr_dot = ref.v - q_err, ref.a - (x1 - ref.v)
    Y_obs = printed_regressors(q1, x1, psi)[1]
    Y_ctr = model.split_regressor(q1, x1, xr_dot, x_r)[1]
    expected = a1 - 5.0 * (Y_ctr + Y_obs).T @ (q2 - q1) - dt * 5.0 * (Y_ctr.T @ (q_err - ref.v) - Y_obs.T @ x1)
    np.testing.assert_allclose(out.a_hat, expected, atol=1e-12)
    np.testing.assert_allclose(out.v_hat, x1 + dt * psi + np.array([30, 20]) * (q2 - q1) - dt * np.array([30, 20]) * x1, atol=1e-12)


def _loop(model, estimator, sigma_deg, seeds, v_hat0=adaptive.OBSERVER_V0_DEG_S):
    traj = quintic_test_trajectory()
    held = HeldSetPoints(traj, 0.012)
    return rovo.simulate(
        model, AdaptiveTracking(model, [500.0, 500.0], [50.0, 50.0]), estimator, traj, reference=held, dt=0.004,
        duration=6.0, q0=traj(0.0).q, v_hat0=None if v_hat0 is None else deg(np.array(v_hat0)),
        sensor=rovo.PositionSensor(float(deg(sigma_deg))), seeds=seeds, allow_divergence=True,
    )


def test_noise_free_published_law_reproduces_table_4_1(model):
    traj = quintic_test_trajectory()
    tr = _loop(model, adaptive.observer_controller(model, traj, law="euler", projected=False), 0.0, [0])
    m = adaptive.adaptive_metrics(tr, model)
    np.testing.assert_allclose(m["pos_err_max_deg"][0], [0.3, 0.4], rtol=0.25)
    assert abs(m["a9_final_kg"][0, 0] - 1.25) < 0.2


def test_printed_sign_drifts_without_noise(model):
    traj = quintic_test_trajectory()
    est = AdaptiveObserver(model, [30, 20], 5.0, discretisation="euler", law="euler-printed-sign",
                           reference=HeldSetPoints(traj, 0.012))
    m = adaptive.adaptive_metrics(_loop(model, est, 0.0, [0]), model)
    assert m["pos_err_max_deg"][0].max() > 3.0  # tracking lost
    assert m["a9_max_kg"][0, 0] > 5.0  # the estimate runs away from 1.25 kg


def test_recommended_law_meets_the_noise_targets_on_20_seeds(model):
    traj = quintic_test_trajectory()
    tr = _loop(model, adaptive.observer_controller(model, traj, law="decorrelated"), 0.0818, list(range(20)))
    m = adaptive.adaptive_metrics(tr, model)
    assert not tr.diverged.any()
    assert np.all(np.median(m["pos_err_max_deg"], axis=0) <= 0.5)
    assert abs(np.median(m["a9_final_kg"]) / 1.25 - 1) <= 0.3
    assert np.all(m["a9_min_kg"] >= 0.0) and np.all(m["a9_max_kg"] <= 5.0)
    assert np.all(m["H_hat_min_eig"] > 0)


@pytest.mark.slow
def test_published_law_bias_grows_like_sigma_squared(model):
    traj = quintic_test_trajectory()
    est = adaptive.observer_controller(model, traj, law="euler", projected=False)
    late = slice(-750, None)
    bias = {}
    for sigma in (0.0, 0.02, 0.04):
        tr = _loop(model, est, sigma, list(range(10)))
        bias[sigma] = np.median(tr.extras["a_hat"][:, late, 0].mean(axis=1))
    b1, b2 = bias[0.0] - bias[0.02], bias[0.0] - bias[0.04]
    assert b1 > 0 and b2 > 0  # noise pulls the estimate down
    assert 2.5 < b2 / b1 < 6.0  # about 4 for twice the noise


def test_projection_keeps_box_and_positive_definite_inertia():
    arm = rovo.models.two_link_point_mass(parameterisation="masses")  # m2 unknown
    ad = ParameterAdaptation(arm, 1.0, bounds=(-10.0, 10.0))
    q = np.array([0.3, 0.4])
    old = np.array([1.0])
    np.testing.assert_allclose(ad.project(old, np.array([20.0]), q), [10.0])  # box
    # m2 = -0.9 kg makes H22 = m2 l2^2 < 0: the update is rejected
    np.testing.assert_allclose(ad.project(old, np.array([-0.9]), q), old)
    np.testing.assert_allclose(ad.project(old, np.array([0.5]), q), [0.5])
    # an overflowed update (NaN, or inf with no box) is rejected, not an error of the eigenvalue solver
    with np.errstate(invalid="ignore"):
        np.testing.assert_allclose(ad.project(np.array([[1.0], [2.0]]), np.array([[np.nan], [0.5]]), q), [[1.0], [0.5]])
        np.testing.assert_allclose(ParameterAdaptation(arm, 1.0).project(old, np.array([np.inf]), q), old)


def test_adaptive_observer_alone_converges_under_any_controller(model):
    """Theorem 4's setting: torques from a non-adaptive controller, no noise; x̂ -> q̇ and â9 -> a9."""
    traj = quintic_test_trajectory()
    known = rovo.models.load("puma560-2dof")
    ctrl_law = ModelBasedTracking(known, [500.0, 500.0], [50.0, 50.0])
    est = AdaptiveObserver(model, [30, 20], 20.0, discretisation="zoh", law="decorrelated", bounds=(0.0, 5.0))

    tr = rovo.simulate(model, ctrl_law, est, traj, dt=0.004, duration=6.0, q0=traj(0.0).q, v_hat0=deg(np.array([10.0, -10.0])))
    err = np.abs(tr.v_hat - tr.v)[0]
    assert err[-500:].max() < 0.01 * np.abs(tr.v).max()
    assert abs(tr.extras["a_hat"][0, -1, 0] - 1.25) < 0.1


def test_slotine_li_thesis_variant_near_table_4_1(model):
    traj = quintic_test_trajectory()
    est = SlotineLiAdaptation(ParameterAdaptation(model, 5.0), [30.0, 20.0], HeldSetPoints(traj, 0.012), True)
    m = adaptive.adaptive_metrics(_loop(model, est, 0.0818, [0, 1, 2], v_hat0=None), model)
    ratio = np.median(m["pos_err_max_deg"], axis=0) / np.array([1.8, 3.4])
    assert np.all((ratio > 0.5) & (ratio < 2.0))


def test_bad_arguments_name_themselves(model):
    with pytest.raises(ValueError, match="gamma must be positive"):
        rovo.AdaptiveObserver(model, K=[30, 20], gamma=0.0).stream(0.004)
    with pytest.raises(ValueError, match="no unknown parameters"):
        rovo.AdaptiveObserver(rovo.models.load("servo"), K=[3], gamma=1.0).stream(0.004)
    with pytest.raises(ValueError, match="law must be one of"):
        rovo.AdaptiveObserver(model, K=[30, 20], gamma=1.0, law="magic").stream(0.004)
    with pytest.raises(ValueError, match="bounds must have lo < hi"):
        rovo.AdaptiveObserver(model, K=[30, 20], gamma=1.0, bounds=(5.0, 0.0)).stream(0.004)
