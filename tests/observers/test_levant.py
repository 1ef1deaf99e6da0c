"""Levant's robust exact differentiator: coefficients, the discrete scheme's accuracy, and what it does not do."""

from __future__ import annotations

import numpy as np
import pytest

from rovo.observers import REGISTRY
from rovo.observers.levant import LAMBDA, Levant, nonrecursive_gains
from support.streams import derivative_chain, jittered_times

#: Velocity error after convergence on a noise-free signal with |q^(m+1)| <= L, divided by L * max(dt)^m:
#: the sampled differentiator's mu_1 (measured 1.2, 2.2, 12, 190 on polynomials and 2.1, 3.5, 17, 340 on a
#: sine at L equal to the bound, with periods jittered by ±25 %), with a margin of about 2.
MU_1 = {1: 3.0, 2: 6.0, 3: 30.0, 4: 600.0}


def jittered(duration, dt, seed=0):
    """Timestamps over ``duration`` with periods ``dt`` jittered by ±25 %."""
    return jittered_times(int(duration / dt), dt, seed=seed)


def run(est, q, t, z0=None):
    """The differentiator's states ``(N, n, m + 1)`` over the samples ``q`` ``(N, n)``; ``z0`` overrides the start."""
    start = None if z0 is None else type(est.init(q[0]))(np.array(z0, dtype=float))
    return derivative_chain(est, q, t, lambda state: state.z, start=start)


def polynomial(t, order):
    """A polynomial of degree ``order`` and its derivatives 0..order at ``t``: ``(N, order + 1)``."""
    c = np.array([0.3, 1.0, -2.0, 1.5, -0.7, 0.4])[: order + 1] * 0.2 ** np.arange(order + 1)
    poly = np.polynomial.Polynomial(c)
    return np.stack([poly.deriv(k)(t) for k in range(order + 1)], -1)


def test_nonrecursive_coefficients_are_the_published_ones():
    """Levant's recursive (1.1, 1.5, 2, 3, 5, 8) in the non-recursive form (as tabulated by Levant, e.g. 2018)."""
    np.testing.assert_allclose(nonrecursive_gains(1), [1.5, 1.1])
    np.testing.assert_allclose(nonrecursive_gains(2), [2.0, 2.12, 1.1], atol=5e-3)
    np.testing.assert_allclose(nonrecursive_gains(3), [3.0, 4.16, 3.06, 1.1], atol=5e-3)
    np.testing.assert_allclose(nonrecursive_gains(4), [5.0, 10.03, 9.30, 4.57, 1.1], atol=5e-3)
    assert LAMBDA == (1.1, 1.5, 2.0, 3.0, 5.0, 8.0)


def signed_power(x, p):
    return np.abs(x) ** p * np.sign(x)


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5])
def test_nonrecursive_form_is_the_recursive_form(order):
    """Right-hand sides of Levant's recursive form (2003) and of the implemented non-recursive form agree."""
    m, L = order, 7.0
    rng = np.random.default_rng(order)
    z = rng.standard_normal((200, m + 1))
    f = rng.standard_normal(200)
    recursive = np.empty_like(z)
    v = -LAMBDA[m] * L ** (1 / (m + 1)) * signed_power(z[:, 0] - f, m / (m + 1)) + z[:, 1]
    recursive[:, 0] = v
    for j in range(1, m):
        v = -LAMBDA[m - j] * L ** (1 / (m + 1 - j)) * signed_power(z[:, j] - v, (m - j) / (m + 1 - j)) + z[:, j + 1]
        recursive[:, j] = v
    recursive[:, m] = -LAMBDA[0] * L * np.sign(z[:, m] - v)
    k = nonrecursive_gains(m)
    j = np.arange(m + 1)
    sigma = (z[:, 0] - f)[:, None]
    shifted = np.concatenate((z[:, 1:], np.zeros((200, 1))), 1)
    nonrecursive = -k * L ** ((j + 1) / (m + 1)) * signed_power(sigma, (m - j) / (m + 1)) + shifted
    np.testing.assert_allclose(nonrecursive, recursive, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_taylor_terms_carry_a_polynomial_exactly(order):
    """Started on a polynomial of degree <= m with a negligible L, the state stays on its derivatives at jittered
    periods; without the Taylor terms (Euler's rule) z_0 would drift by dt^2 q''/2 a step."""
    t = 0.5 + jittered(2.0, 0.004, seed=order)
    truth = polynomial(t, order)
    z = run(Levant(1, L=1e-12, order=order), truth[:, :1], t, z0=truth[:1])[:, 0]
    np.testing.assert_allclose(z, truth, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
@pytest.mark.parametrize("L", [10.0, 1000.0])
def test_error_on_a_polynomial_settles_in_the_band_of_the_discrete_scheme(order, L):
    """Noise-free polynomial of degree m (so q^(m+1) = 0): after convergence |v_hat - v| <= mu_1 L dt^m, a band
    that shrinks as dt^m (exact in the limit), but not to rounding at a finite dt."""
    errors = {}
    for dt in (0.004, 0.001):
        t = jittered(8.0, dt, seed=order)
        truth = polynomial(t, order)
        z = run(Levant(1, L=L, order=order), truth[:, :1], t)[:, 0]
        late = t > 4.0
        errors[dt] = np.max(np.abs(z[late, 1] - truth[late, 1]))
        assert errors[dt] <= MU_1[order] * L * np.max(np.diff(t)) ** order
        assert errors[dt] > 1e-3 * L * dt**order  # the discrete sign never rests: a band, not an exact zero
    assert errors[0.001] < errors[0.004] / (0.25 * 4**order)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_error_on_a_sine_is_bounded_when_L_bounds_the_derivative_and_large_when_not(order):
    A, w = 0.5, 2 * np.pi * 0.5
    t = jittered(10.0, 0.004, seed=10 + order)
    q = (A * np.sin(w * t))[:, None]
    v = A * w * np.cos(w * t)
    late = t > 5.0
    bound = A * w ** (order + 1)  # max |q^(m+1)|
    for factor in (1.0, 3.0):
        z = run(Levant(1, L=factor * bound, order=order), q, t)[:, 0]
        assert np.max(np.abs(z[late, 1] - v[late])) <= MU_1[order] * factor * bound * np.max(np.diff(t)) ** order
    z = run(Levant(1, L=bound / 50, order=order), q, t)[:, 0]
    assert np.max(np.abs(z[late, 1] - v[late])) > 0.5 * A * w  # too small an L: it cannot follow


def test_noise_passes_as_L_to_the_power_one_over_m_plus_one():
    """With bounded noise the velocity error grows with L (the price of a larger bound), and the default beats the
    difference by far on 0.08° noise at 250 Hz."""
    rng = np.random.default_rng(0)
    t = jittered(6.0, 0.004, seed=1)
    A, w = 0.5, 2 * np.pi * 0.5
    q = (A * np.sin(w * t) + np.deg2rad(0.0818) * rng.standard_normal(len(t)))[:, None]
    v = A * w * np.cos(w * t)
    late = t > 2.0
    rms = {}
    for L in (20.0, 100.0, 2000.0):
        z = run(Levant(1, L=L, order=2), q, t)[:, 0]
        rms[L] = np.sqrt(np.mean((z[late, 1] - v[late]) ** 2))
    difference = np.sqrt(np.mean((np.diff(q[:, 0]) / np.diff(t) - v[1:])[late[1:]] ** 2))
    assert rms[100.0] < rms[2000.0] and rms[100.0] < 0.15 * difference


def test_order_is_an_integer_and_the_state_has_one_entry_per_derivative():
    est = Levant(3, L=[1.0, 2.0, 3.0], order=3.0)  # the command line gives 3.0
    assert est.order == 3 and est.init(np.zeros(3)).z.shape == (3, 4)
    with pytest.raises(ValueError, match="order must be an integer in"):
        Levant(2, order=6)
    with pytest.raises(ValueError, match="order must be an integer"):
        Levant(2, order=2.5)
    with pytest.raises(ValueError, match="L must be positive"):
        Levant(2, L=-1.0)


def test_batched_bounds_are_independent_differentiators():
    L = np.array([[10.0, 100.0], [1000.0, 1.0]])
    t = jittered(1.0, 0.004, seed=3)
    q = np.stack((np.sin(t), np.cos(2 * t)), -1)
    batch = run(Levant(2, L=L), np.broadcast_to(q[:, None], (len(t), 2, 2)), t)
    for b in range(2):
        np.testing.assert_array_equal(batch[:, b], run(Levant(2, L=L[b]), q, t))


def test_registered_with_order_and_bound():
    spec = REGISTRY["levant"]
    L, order = spec.parameters
    assert L.name == "L" and L.log_scale and "rad/s^" in L.unit
    assert (order.name, order.integer, order.low, order.high, order.default) == ("order", True, 1, 4, 2)
