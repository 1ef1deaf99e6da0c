"""The smoother contract, for every smoother of rovo.smoothers: registered, batched equals looped, clear errors, exact where it must be.

The RTS smoothers are checked against the conditional mean of their
linear-Gaussian model computed densely (the joint covariance of every state
and measurement), not against their own recursions.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import numpy as np
import pytest

import rovo
import rovo.smoothers
from rovo.models import LinearServo, ServoParams
from rovo.observers._kinematic import taylor_matrix
from rovo.observers.ekf import ROS2_GAMMA
from rovo.observers.kalman_kinematic import INITIAL_ACCELERATION_STD, INITIAL_VELOCITY_STD, process_noise
from rovo.smoothers import SMOOTHERS, Smoother, get
from rovo.studies.excitation import synthesize_logs

PUMA = rovo.models.load("puma560-2dof")
SIGMA = float(np.deg2rad(0.0818))


def _smoother_classes() -> set[type]:
    found = set()
    for info in pkgutil.iter_modules(rovo.smoothers.__path__):
        module = importlib.import_module(f"rovo.smoothers.{info.name}")
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if (issubclass(obj, Smoother) and not inspect.isabstract(obj) and obj.__module__ == module.__name__
                    and not obj.__name__.startswith("_")):
                found.add(obj)
    return found


def test_every_smoother_class_is_registered():
    registered = {spec.functional for spec in SMOOTHERS.values()}
    classes = _smoother_classes()
    assert len(classes) >= 6
    assert classes <= registered, classes - registered


@pytest.fixture(scope="module")
def run():
    """A 250 Hz PUMA excitation log (2 s) with jittered timestamps, and a second noise draw of it."""
    (syn,) = synthesize_logs(PUMA, n_logs=1, duration=2.0, rate=250.0, sigma=SIGMA, seed=2)
    rng = np.random.default_rng(0)
    t = syn.log.t + np.r_[0.0, rng.uniform(-4e-4, 4e-4, len(syn.log.t) - 1)]
    q2 = syn.q + SIGMA * rng.standard_normal(syn.q.shape)
    return t, np.stack([syn.log.q, q2]), syn.log.tau, syn.v


def build(name: str):
    return get(name).build(PUMA, n_dof=2)


@pytest.mark.parametrize("name", list(SMOOTHERS))
def test_batched_equals_looped(name, run):
    t, qs, tau, v_true = run
    sm = build(name)
    batched = sm.smooth(t, qs, np.broadcast_to(tau, qs.shape))
    assert batched.v.shape == batched.a.shape == qs.shape
    for k in range(2):
        single = sm.smooth(t, qs[k], tau)
        np.testing.assert_allclose(batched.v[k], single.v, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(batched.a[k], single.a, rtol=1e-10, atol=1e-8)
    assert np.all(np.isfinite(batched.v)) and np.all(np.isfinite(batched.a))
    inner = slice(50, -50)  # a sane estimate, whatever the defaults: within 0.2 rad/s RMS of the truth
    assert np.sqrt(np.mean((batched.v[0][inner] - v_true[inner]) ** 2)) < 0.2


@pytest.mark.parametrize("name", list(SMOOTHERS))
def test_bad_input_is_named(name, run):
    t, qs, tau, _ = run
    sm = build(name)
    q = qs[0]
    with pytest.raises(ValueError, match="t must be strictly increasing"):
        sm.smooth(t[::-1], q, tau)
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 501, 2\)"):
        sm.smooth(t, q[:, :1], tau)
    bad = q.copy()
    bad[7, 1] = np.nan
    with pytest.raises(ValueError, match="q must be finite"):
        sm.smooth(t, bad, tau)
    with pytest.raises(ValueError, match=r"t must have shape \(N,\) with N >= 5"):
        sm.smooth(t[:3], q[:3], tau[:3])
    if sm.needs_torque:
        with pytest.raises(ValueError, match="needs the torque tau"):
            sm.smooth(t, q)


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="cutoff must be positive"):
        get("butterworth").build(n_dof=2, cutoff=-1.0)
    with pytest.raises(ValueError, match="cutoff must be below half the sampling rate"):
        get("butterworth").build(n_dof=1, cutoff=200.0).smooth(np.arange(50) * 0.004, np.zeros((50, 1)))
    with pytest.raises(ValueError, match=r"degree must be an integer in \[2, 10\]"):
        get("local-polynomial").build(n_dof=2, degree=1)
    with pytest.raises(ValueError, match="does not use K"):
        get("kalman-ca-rts").build(n_dof=2, K=3.0)
    with pytest.raises(ValueError, match="no forward-dynamics derivatives"):
        get("ekf-rts").build(rovo.models.load("puma560-3dof-planar"))
    with pytest.raises(ValueError, match="an offline method must be auto or one of butterworth"):
        get("nothing")


@pytest.mark.parametrize("degree", [2, 3, 5])
def test_a_local_polynomial_reproduces_a_polynomial_of_its_degree_at_every_row(degree):
    rng = np.random.default_rng(degree)
    t = np.cumsum(rng.uniform(0.003, 0.005, 300))
    c = rng.standard_normal((degree + 1, 2))
    q = np.stack([np.polyval(c[:, j], t) for j in range(2)], axis=1)
    v = np.stack([np.polyval(np.polyder(c[:, j]), t) for j in range(2)], axis=1)
    a = np.stack([np.polyval(np.polyder(c[:, j], 2), t) for j in range(2)], axis=1)
    out = get("local-polynomial").build(n_dof=2, degree=degree, half_width=0.03).smooth(t, q)
    np.testing.assert_allclose(out.v, v, rtol=0, atol=1e-8 * np.abs(v).max())
    np.testing.assert_allclose(out.a, a, rtol=0, atol=1e-7 * np.abs(a).max())


def test_the_butterworth_keeps_a_constant_and_differences_a_parabola_exactly():
    rng = np.random.default_rng(5)
    t = np.cumsum(rng.uniform(0.003, 0.005, 300))
    out = get("butterworth").build(n_dof=1, cutoff=5.0).smooth(t, np.full((300, 1), 0.7))
    np.testing.assert_allclose(out.v, 0.0, atol=1e-10)
    from rovo.smoothers.base import gradient

    x = 1.0 + 2.0 * t - 3.0 * t**2
    np.testing.assert_allclose(gradient(x, t), 2.0 - 6.0 * t, rtol=0, atol=1e-9)


def conditional_mean(Phis, Gs, Qs, m0, P0, y, R, first=0):
    """E[X | y] of x_i = Phi_i x_{i-1} + G_i + w_i (w_i ~ N(0, Q_i)), x_0 ~ N(m0, P0), y_i = x_i[0] + N(0, R) for i >= first: dense, (N, m)."""
    N, m = len(y), len(m0)
    means, covs = [m0], [P0]
    for i in range(1, N):
        means.append(Phis[i] @ means[-1] + Gs[i])
        covs.append(Phis[i] @ covs[-1] @ Phis[i].T + Qs[i])
    C = np.zeros((N * m, N * m))
    for i in range(N):
        C[i * m:(i + 1) * m, i * m:(i + 1) * m] = covs[i]
        block = covs[i]
        for j in range(i + 1, N):  # Cov(x_j, x_i) = Phi_j ... Phi_{i+1} Sigma_i
            block = Phis[j] @ block
            C[j * m:(j + 1) * m, i * m:(i + 1) * m] = block
            C[i * m:(i + 1) * m, j * m:(j + 1) * m] = block.T
    rows = np.arange(first, N)
    H = np.zeros((rows.size, N * m))
    H[np.arange(rows.size), rows * m] = 1.0
    mean = np.concatenate(means)
    gain = C @ H.T @ np.linalg.inv(H @ C @ H.T + R * np.eye(rows.size))
    return (mean + gain @ (y[rows] - H @ mean)).reshape(N, m)


@pytest.mark.parametrize("name, order", [("kalman-cv-rts", 1), ("kalman-ca-rts", 2)])
def test_the_kinematic_rts_is_the_conditional_mean(name, order):
    rng = np.random.default_rng(order)
    N, q_c, sigma = 60, 40.0, 2e-3
    t = np.cumsum(rng.uniform(0.003, 0.005, N))
    y = np.cumsum(0.01 * rng.standard_normal(N))
    m = order + 1
    Phis = [None] + [taylor_matrix(t[i] - t[i - 1], m) for i in range(1, N)]
    Qs = [None] + [q_c * process_noise(t[i] - t[i - 1], order) for i in range(1, N)]
    m0 = np.r_[y[0], np.zeros(order)]
    P0 = np.diag([sigma**2, INITIAL_VELOCITY_STD**2, INITIAL_ACCELERATION_STD**2][:m])
    # the filter's start (q0 = y0 with variance R) is a prior; y0 is then measured again
    expected = conditional_mean(Phis, [np.zeros(m)] * N, Qs, m0, P0, y, sigma**2)
    out = get(name).build(n_dof=1, q_c=q_c, sigma=sigma).smooth(t, y[:, None])
    # the dense solution's own rounding (a 180 x 180 covariance of condition ~1e12) is ~1e-9 relative
    np.testing.assert_allclose(out.v[:, 0], expected[:, 1], rtol=1e-8, atol=1e-9 * np.abs(expected[:, 1]).max())
    if order == 2:
        np.testing.assert_allclose(out.a[:, 0], expected[:, 2], rtol=1e-8, atol=1e-9 * np.abs(expected[:, 2]).max())


def ros2_step(Z):
    eye = np.eye(Z.shape[0])
    W_inv = np.linalg.inv(eye - ROS2_GAMMA * Z)
    return W_inv @ W_inv @ (eye + (1 - 2 * ROS2_GAMMA) * Z)


@pytest.mark.parametrize("disturbance", [False, True])
def test_the_ekf_rts_on_a_linear_model_is_the_conditional_mean(disturbance):
    """The servo m q'' + b q' = u + d: linear-Gaussian with the ROS2 transition, so the EKF-RTS is its exact smoother."""
    mass, b, sigma_tau, sigma_q, v0_std, sigma_d, d0_std = 1.166, 4.54, 0.7, 2e-3, 0.5, 0.3, 4.0
    servo = LinearServo(ServoParams(m=mass, b=b))
    rng = np.random.default_rng(7)
    N = 60
    t = np.cumsum(rng.uniform(0.003, 0.005, N))
    y = np.cumsum(0.01 * rng.standard_normal(N))
    u = 2.0 * rng.standard_normal(N)
    A = np.array([[0, 1, 0, 0], [0, -b / mass, 1 / mass, 1 / mass], [0, 0, 0, 0], [0, 0, 0, 0]], dtype=float)
    keep = [0, 1, 2, 3] if disturbance else [0, 1, 3]
    A = A[np.ix_(keep, keep)]
    k = len(keep) - 1
    Phis, Gs, Qs = [None], [None], [None]
    for i in range(1, N):
        dt = t[i] - t[i - 1]
        R = ros2_step(dt * A)
        Phis.append(R[:k, :k])
        Gs.append(R[:k, k] * u[i - 1])
        Q = sigma_tau**2 * np.outer(R[:k, k], R[:k, k])
        if disturbance:
            Q[2, 2] += sigma_d**2 * dt
        Qs.append(Q)
    m0 = np.r_[y[0], (y[1] - y[0]) / (t[1] - t[0]), [0.0] * disturbance]
    P0 = np.diag([sigma_q**2, v0_std**2] + [d0_std**2] * disturbance)
    # the filter's start is the state at row 0 (q0 = y0 with variance sigma_q^2): y0 is not measured again
    expected = conditional_mean(Phis, Gs, Qs, m0, P0, y, sigma_q**2, first=1)
    kw = dict(sigma_tau=sigma_tau, sigma_q=sigma_q, v0_std=v0_std, steps_per_period=1)  # the dense model: one ROS2 step
    if disturbance:
        kw.update(sigma_d=sigma_d, d0_std=d0_std)
    name = "ekf-disturbance-rts" if disturbance else "ekf-rts"
    out = get(name).build(servo, **kw).smooth(t, y[:, None], u[:, None])
    np.testing.assert_allclose(out.v[:, 0], expected[:, 1], rtol=1e-9, atol=1e-9 * np.abs(expected[:, 1]).max())
    d = expected[:, 2] if disturbance else 0.0
    np.testing.assert_allclose(out.a[:, 0], (u + d - b * expected[:, 1]) / mass, rtol=1e-8, atol=1e-9)


def test_the_model_based_smoother_beats_the_causal_filter_on_an_exact_model():
    """Exact-model PUMA log: the RTS pass also uses the rows after i, so its error is below the causal filter's (same ROS2 step)."""
    from rovo.observers.whole_log import estimate_velocities

    (syn,) = synthesize_logs(PUMA, n_logs=1, duration=4.0, rate=250.0, sigma=SIGMA, seed=0)
    late = syn.log.t > 1.0
    causal = estimate_velocities(PUMA, syn.log, "ekf", sigma_tau=0.01, prediction="ros2")
    smoothed = get("ekf-rts").build(PUMA, sigma_tau=0.01).smooth(syn.log.t, syn.log.q, syn.log.tau)
    err_c = np.sqrt(np.mean((causal[late] - syn.v[late]) ** 2, axis=0))
    err_s = np.sqrt(np.mean((smoothed.v[late] - syn.v[late]) ** 2, axis=0))
    assert np.all(err_s < err_c), (err_s, err_c)  # the floor of the ROS2 step at 250 Hz is common to both
