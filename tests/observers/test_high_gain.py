"""Linear high-gain observer: poles, exact sampling (against expm and an ODE solver), a ramp, the limits of eps."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from rovo.observers import REGISTRY
from rovo.observers.high_gain import HighGain, HighGainState, error_matrix
from support.streams import derivative_chain, jittered_times

DT = 0.004


def run(est, q, t, v0=None):
    """Every state ``x`` ``(N, n, m + 1)`` over the samples ``q`` ``(N, n)``."""
    return derivative_chain(est, q, t, lambda state: state.x, v0)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
@pytest.mark.parametrize("eps", [0.003, 0.5])
def test_continuous_error_poles_are_all_at_minus_one_over_eps(order, eps):
    M = error_matrix(order, eps)
    np.testing.assert_allclose(np.poly(M), np.poly(np.full(order + 1, -1.0 / eps)), rtol=1e-9)
    # a repeated pole: the computed eigenvalues scatter as eps^(1/(r+1)) of rounding around it
    np.testing.assert_allclose(np.linalg.eigvals(M), -1.0 / eps, rtol=1e-3 if order < 4 else 1e-2)
    # the gains are alpha_j / eps^j with the binomial alpha of (s + 1)^(r + 1)
    alpha = np.poly(np.full(order + 1, -1.0))[1:]
    np.testing.assert_allclose(-M[:, 0], alpha / eps ** np.arange(1, order + 2), rtol=1e-12)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_transition_is_the_matrix_exponential_for_any_eps_and_period(order):
    eps = np.array([1e-3, 0.02, 0.7])
    est = HighGain(3, eps=eps, order=order)
    k = np.arange(order + 1)
    for dt in (1e-5, 0.004, 0.5):
        phi = est.transition(dt)
        for j in range(3):
            expected = scipy.linalg.expm(error_matrix(order, eps[j]) * dt)
            # compared in the scaled coordinates eps^i x_i, where every entry is O(1) at most
            scale = eps[j] ** (k[:, None] - k[None, :])
            np.testing.assert_allclose(phi[j] * scale, expected * scale, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("eps,dt", [(0.02, 0.004), (1e-4, 0.004), (2.0, 0.004), (0.01, 0.3)])
def test_discrete_update_has_the_sampled_poles_and_is_stable(order, eps, dt):
    """The update's homogeneous part, probed with zero input, has every eigenvalue at exp(-dt/eps) < 1."""
    est = HighGain(1, eps=eps, order=order)
    size = order + 1
    columns = []
    for k in range(size):
        x = np.zeros((1, size))
        x[0, k] = 1.0
        new, _ = est.step(HighGainState(x, np.zeros(1)), np.zeros(1), None, dt)
        columns.append(new.x[0])
    Phi = np.array(columns).T
    z = np.exp(-dt / eps)
    np.testing.assert_allclose(np.poly(Phi), np.poly(np.full(size, z)), rtol=1e-8, atol=1e-12)
    assert np.max(np.abs(np.linalg.eigvals(Phi))) < 1.0
    k = np.arange(size)
    scale = eps ** (k[:, None] - k[None, :])
    expected = scipy.linalg.expm(error_matrix(order, eps) * dt)
    np.testing.assert_allclose(Phi * scale, expected * scale, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_exact_on_a_ramp_after_convergence_at_jittered_periods(order):
    t = jittered_times(1500, DT, seed=order)
    v = np.array([0.8, -2.5])
    q = np.array([0.3, -1.0]) + np.outer(t, v)
    x = run(HighGain(2, eps=[0.02, 0.05], order=order), q, t)
    np.testing.assert_allclose(x[-300:, :, 1], np.broadcast_to(v, (300, 2)), rtol=0, atol=1e-10)
    np.testing.assert_allclose(x[-300:, :, 0], q[-300:], rtol=0, atol=1e-12)
    if order >= 2:
        np.testing.assert_allclose(x[-300:, :, 2], 0.0, atol=1e-8)
    assert np.max(np.abs(x[1:10, :, 1] - v)) > 0.1  # started at v0 = 0: the transient is real


def test_first_order_observer_lags_a_parabola():
    """Order 1 assumes a bounded velocity change: a constant acceleration a leaves a lag of 2 eps a in v_hat."""
    t = jittered_times(2000, DT, seed=5)
    a, eps = 3.0, 0.02
    q = (0.5 * a * t**2)[:, None]
    x = run(HighGain(1, eps=eps, order=1), q, t)
    np.testing.assert_allclose(a * t[-1] - x[-1, 0, 1], 2 * eps * a, rtol=0.02)


def test_equals_the_continuous_observer_driven_by_the_interpolated_samples():
    """Against an ODE solver: the continuous observer with q(t) the line between consecutive samples."""
    order, eps = 2, 0.03
    t = jittered_times(150, DT, seed=6)
    q = np.sin(3 * t) + 0.2 * np.cos(11 * t)
    x_hat = run(HighGain(1, eps=eps, order=order), q[:, None], t, v0=np.array([0.4]))[:, 0]
    M = error_matrix(order, eps)
    H = -M[:, 0]
    A = M + np.outer(H, np.eye(order + 1)[0])  # the shift
    x = np.array([q[0], 0.4, 0.0])
    for i in range(1, len(t)):
        slope = (q[i] - q[i - 1]) / (t[i] - t[i - 1])

        def rhs(s, y, i=i, slope=slope):
            return A @ y + H * (q[i - 1] + slope * (s - t[i - 1]) - y[0])

        x = scipy.integrate.solve_ivp(rhs, (t[i - 1], t[i]), x, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]
        np.testing.assert_allclose(x_hat[i], x, rtol=1e-8, atol=1e-9)


def test_eps_to_zero_is_the_backward_difference_and_large_eps_holds_v0():
    t = jittered_times(50, DT, seed=7)
    q = np.sin(t)[:, None] + 1e-3 * np.random.default_rng(8).standard_normal((len(t), 1))
    fast = run(HighGain(1, eps=1e-7, order=1), q, t)[:, 0, 1]
    np.testing.assert_allclose(fast[1:], np.diff(q[:, 0]) / np.diff(t), rtol=1e-9)
    slow = run(HighGain(1, eps=1e4, order=1), q, t, v0=np.array([0.25]))[:, 0, 1]
    np.testing.assert_allclose(slow, 0.25, atol=1e-3)


def test_batched_time_constants_are_independent_observers():
    eps = np.array([[0.01, 0.1], [0.05, 0.002]])
    t = jittered_times(100, DT, seed=9)
    q = np.stack((np.sin(t), np.cos(2 * t)), -1)
    batch = run(HighGain(2, eps=eps), np.broadcast_to(q[:, None], (len(t), 2, 2)), t)
    for b in range(2):
        np.testing.assert_allclose(batch[:, b], run(HighGain(2, eps=eps[b]), q, t), rtol=0, atol=1e-13)


def test_parameters_are_checked_and_registered():
    with pytest.raises(ValueError, match="eps must be positive"):
        HighGain(2, eps=0.0)
    with pytest.raises(ValueError, match="order must be an integer in"):
        HighGain(2, order=5)
    eps, order = REGISTRY["high-gain"].parameters
    assert (eps.name, eps.unit, eps.log_scale) == ("eps", "s", True)
    assert order.integer and order.low == 1
