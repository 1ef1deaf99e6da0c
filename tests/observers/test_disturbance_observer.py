"""The disturbance-estimating reduced-order observer: reduction to the thesis observer, integral action, error poles."""

from __future__ import annotations

import numpy as np
import pytest

import rovo
from rovo.studies.excitation import synthesize_logs
from rovo.logs import Log
from rovo.models import LinearServo, ServoParams
from rovo.observers import DisturbanceObserver, ReducedOrderObserver
from rovo.observers.reduced_order import zoh_factor
from rovo.observers.whole_log import estimate_log, estimate_velocities

PUMA = rovo.models.load("puma560-2dof")
DT = 0.004


@pytest.fixture(scope="module")
def exact_log():
    """A noise-free PUMA excitation log and its true velocity."""
    (syn,) = synthesize_logs(PUMA, n_logs=1, duration=16.0, seed=3, sigma=0.0)
    return syn.log, syn.v


@pytest.fixture(scope="module")
def noisy_log():
    (syn,) = synthesize_logs(PUMA, n_logs=1, duration=4.0, seed=5)
    return syn.log


def run_functional(est, log, v0=None):
    state = est.init(log.q[0], v0)
    out = [est.initial_estimate(state, np.zeros(est.n_dof) if v0 is None else v0).v_hat]
    for i in range(1, len(log.t)):
        state, e = est.step(state, log.q[i], log.tau[i - 1], log.t[i] - log.t[i - 1])
        out.append(e.v_hat)
    return np.array(out)


@pytest.mark.parametrize("disc", ["euler", "zoh", "semi-implicit"])
def test_zero_disturbance_gain_is_the_thesis_observer(noisy_log, disc):
    K = [8.0, 12.0]
    thesis = run_functional(ReducedOrderObserver(PUMA, K, disc), noisy_log)
    dob = run_functional(DisturbanceObserver(PUMA, K, disc, K_d=0.0), noisy_log)
    np.testing.assert_array_equal(dob, thesis)
    stream, ref = DisturbanceObserver(PUMA, K, K_d=0.0, discretisation=disc).stream(DT), ReducedOrderObserver(PUMA, K, discretisation=disc).stream(DT)
    stream.reset(noisy_log.q[0])
    ref.reset(noisy_log.q[0])
    for i in range(1, 200):
        np.testing.assert_array_equal(stream.update(noisy_log.q[i], noisy_log.tau[i - 1]), ref.update(noisy_log.q[i], noisy_log.tau[i - 1]))
    np.testing.assert_array_equal(stream.estimate.d_hat, 0.0)


@pytest.mark.parametrize("form", ["torque", "acceleration"])
def test_constant_torque_offset_leaves_no_velocity_bias(exact_log, form):
    """The arm gets tau + dtau; the log (and the estimators) see tau only."""
    log, v_true = exact_log
    dtau = np.array([5.0, -2.0])
    seen = Log(log.t, log.q, log.tau - dtau)
    late = log.t > 8.0
    K = 10.0
    bias_thesis = np.mean(estimate_velocities(PUMA, seen, "observer", K=K)[late] - v_true[late], axis=0)
    # the thesis observer's bias: x̃ = (HK + F)^{-1} dtau, i.e. the estimate is low by it
    predicted = -np.mean(np.linalg.solve(K * PUMA.H(log.q[late]) + PUMA.F, dtau), axis=0)
    np.testing.assert_allclose(bias_thesis, predicted, rtol=0.02)
    out = estimate_log(PUMA, seen, "observer-dob", K=K, K_d=1.0, disturbance=form)
    bias = np.mean(out.v_hat[late] - v_true[late], axis=0)
    # the acceleration form tracks H^{-1}(q) dtau as q moves, with a lag: a small residue
    assert np.all(np.abs(bias) < (2e-3 if form == "torque" else 1e-2) * np.abs(predicted)), (bias, predicted)
    if form == "torque":
        np.testing.assert_allclose(out.extras["d_hat"][late].mean(axis=0), dtau, rtol=0.01)


def test_disturbance_converges_at_rest_exactly():
    """At rest with gravity offset by dtau, the estimate settles on v = 0 and d = dtau to rounding."""
    q = np.array([0.3, -0.4])
    dtau = np.array([3.0, 1.0])
    est = DisturbanceObserver(PUMA, [10.0, 10.0], K_d=2.0).stream(DT)
    est.reset(q)
    tau = (PUMA.g(q) - dtau).tolist()
    for _ in range(5000):
        v = est.update(q, tau)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    np.testing.assert_allclose(est.estimate.d_hat, dtau, rtol=1e-10)


def discrete_error_matrix(k, k_d, dt, rule):
    """The docstring's error matrix of (x̃, z) for a frictionless joint."""
    if rule == "euler":
        eps, phi = 1.0 - k * dt, 1.0
    else:
        eps, phi = np.exp(-k * dt), float(zoh_factor(k * dt))
    return np.array([[eps, dt * phi], [-k * k_d * dt * phi, 1.0 - k_d * dt * (1.0 - phi)]])


@pytest.mark.parametrize("rule", ["euler", "zoh", "semi-implicit"])
@pytest.mark.parametrize("k,k_d,dt", [(10.0, 1.0, 0.004), (50.0, 20.0, 0.01), (300.0, 40.0, 0.004), (5.0, 100.0, 0.01)])
def test_discrete_error_poles_match_the_docstring(rule, k, k_d, dt):
    """Eigenvalues of the update's linear part on a point mass (the servo without damping) against the closed form."""
    m = 2.5
    model = LinearServo(ServoParams(m=m, b=0.0))
    est = DisturbanceObserver(model, k, rule, K_d=k_d)
    if rule == "euler" and k_d * dt >= 1.0:  # refused, and rightly: the docstring's matrix is not stable there
        with pytest.raises(ValueError, match="under Euler's rule"):
            est.check_dt(dt)
        assert np.max(np.abs(np.linalg.eigvals(discrete_error_matrix(k, k_d, dt, rule)))) >= 1.0
        return
    q_prev, q, tau = np.array([0.1]), np.array([0.1013]), np.array([0.7])

    def update(x, d):
        state, _ = est.step(est.init(q_prev)._replace(x_hat=np.array([x]), d_hat=np.array([d])), q, tau, dt)
        return np.array([state.x_hat[0], state.d_hat[0]])

    base = update(0.0, 0.0)
    M = np.stack([update(1.0, 0.0) - base, update(0.0, 1.0) - base], axis=1)  # exact: the update is affine
    # in the error coordinates (x̃ = v - x̂, z = (d - d̂)/m) the matrix is diag(1, 1/m) M diag(1, m)
    A = np.diag([1.0, 1.0 / m]) @ M @ np.diag([1.0, m])
    np.testing.assert_allclose(A, discrete_error_matrix(k, k_d, dt, rule), rtol=1e-12, atol=1e-14)
    eps, phi = np.diag(discrete_error_matrix(k, k_d, dt, rule))[0], (1.0 if rule == "euler" else float(zoh_factor(k * dt)))
    c = 1.0 - k_d * dt * (1.0 - phi)
    roots = np.roots([1.0, -(1.0 + eps - k_d * dt * (1.0 - phi)), eps * c + k * k_d * dt**2 * phi**2])
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(M)), np.sort_complex(roots), rtol=1e-10)
    if k * dt < 0.1 and k_d * dt < 0.01:  # e^{s dt} of the continuous poles s^2 + k s + k k_d, to first order
        s = np.roots([1.0, k, k * k_d])
        np.testing.assert_allclose(np.sort_complex(roots), np.sort_complex(np.exp(s * dt)), atol=2 * (k * dt) ** 2)
    if k_d * dt < (1.0 if rule == "euler" else 2.0):
        assert np.all(np.abs(roots) < 1.0)


def test_streaming_equals_functional_on_a_stiff_urdf_arm():
    """UR5 with Coulomb friction: the semi-implicit rule, torque form, both forms agree to 1e-12."""
    pytest.importorskip("pinocchio")
    from rovo.models.urdf import example_robot, from_urdf

    arm = from_urdf(example_robot("ur5"), coulomb=[2.0] * 6)
    n, dt = arm.n_dof, 0.002
    rng = np.random.default_rng(0)
    t = np.arange(150) * dt
    q = arm.q_reference + 0.2 * np.sin(np.outer(t, rng.uniform(1, 3, n))) + 1e-4 * rng.standard_normal((150, n))
    tau = arm.g(q) + rng.standard_normal((150, n))
    for form in ("torque", "acceleration"):
        est = DisturbanceObserver(arm, 20.0, K_d=5.0, disturbance=form)
        assert est.resolved(dt) == "semi-implicit"
        functional = run_functional(est, Log(t, q, tau))
        stream = DisturbanceObserver(arm, 20.0, K_d=5.0, disturbance=form).stream(dt)
        got = [stream.reset(q[0])] + [stream.update(q[i], tau[i - 1]) for i in range(1, 150)]
        np.testing.assert_allclose(np.array(got), functional, rtol=0, atol=1e-12)


def test_bad_disturbance_gain_and_form_are_named():
    with pytest.raises(ValueError, match="K_d must be >= 0"):
        DisturbanceObserver(PUMA, 10.0, K_d=-1.0)
    with pytest.raises(ValueError, match="K_d must have 2 entries"):
        DisturbanceObserver(PUMA, 10.0, K_d=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="disturbance must be one of"):
        DisturbanceObserver(PUMA, 10.0, disturbance="force")
    with pytest.raises(ValueError, match="K_d \\* dt must be < 1.5"):
        DisturbanceObserver(PUMA, 10.0, K_d=200.0).stream(0.01)
