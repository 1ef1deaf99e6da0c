"""Causal Savitzky–Golay differentiator: exactness on real timestamps, scipy's coefficients, the start, the buffer."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal
import sympy as sp

from rovo.observers import REGISTRY
from rovo.observers.savitzky_golay import SavitzkyGolay, slope_weights
from support.streams import run

DT = 0.004


def irregular_times(n_steps, seed=0, low=0.2, high=3.0):
    """Strongly irregular timestamps: periods uniform in [low, high] * DT (dropped samples, bursts)."""
    rng = np.random.default_rng(seed)
    return 10.0 + np.concatenate(([0.0], np.cumsum(DT * rng.uniform(low, high, n_steps))))


def velocities(est, q, t, v0=None):
    """The estimated velocities ``(N, n)`` over the samples ``q`` ``(N, n)`` (from ``v0``, default 0) and the last state."""
    states, estimates = run(est, q, t, np.zeros_like(q[0]) if v0 is None else v0)
    return np.array([e.v_hat for e in estimates]), states[-1]


@pytest.mark.parametrize("degree", [1, 2, 3, 4])
@pytest.mark.parametrize("window", [7, 30])
def test_exact_on_a_polynomial_of_its_degree_at_irregular_times(degree, window):
    t = irregular_times(200, seed=degree)
    coef = np.array([[0.5, -1.0, 2.0, 0.3, -0.2], [-1.0, 0.4, -0.6, 1.1, 0.05]])[:, : degree + 1]
    polys = [np.polynomial.Polynomial(c, domain=[t[0], t[-1]], window=[-1, 1]) for c in coef]
    q = np.stack([p(t) for p in polys], -1)
    v = np.stack([p.deriv()(t) for p in polys], -1)
    v_hat, _ = velocities(SavitzkyGolay(2, window=window, degree=degree), q, t)
    # exact as soon as degree + 1 samples exist (before that the degree is lowered)
    np.testing.assert_allclose(v_hat[degree:], v[degree:], rtol=1e-8, atol=1e-8 * np.max(np.abs(v)))


def test_a_polynomial_of_higher_degree_is_not_fitted_exactly():
    t = irregular_times(100, seed=9)
    q = ((t - 10.0) ** 3)[:, None]
    v_hat, _ = velocities(SavitzkyGolay(1, window=15, degree=2), q, t)
    assert np.max(np.abs(v_hat[20:, 0] - 3 * (t[20:] - 10.0) ** 2)) > 1e-6


@pytest.mark.parametrize("window,degree", [(5, 2), (11, 1), (31, 2), (31, 3), (60, 3)])
def test_uniform_grid_gives_scipys_savgol_coefficients(window, degree):
    coeffs = scipy.signal.savgol_coeffs(window, degree, deriv=1, delta=DT, pos=window - 1, use="dot")
    rng = np.random.default_rng(window + degree)
    n = 3 * window
    t = np.arange(n) * DT
    q = rng.standard_normal((n, 2))
    v_hat, _ = velocities(SavitzkyGolay(2, window=window, degree=degree), q, t)
    for i in range(window - 1, n):
        np.testing.assert_allclose(v_hat[i], coeffs @ q[i - window + 1 : i + 1], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("degree", [2, 5])
def test_weights_match_exact_rational_least_squares(degree):
    """Against the pseudo-inverse in exact arithmetic (scipy's own coefficients lose digits at high degree)."""
    window = 31
    x = sp.Matrix([[sp.Integer(k - window + 1) ** j for j in range(degree + 1)] for k in range(window)])
    exact = (x.T * x).inv() * x.T
    expected = np.array([float(c) for c in exact.row(1)]) / DT  # slope at x = 0, the newest sample
    ages = (window - 1 - np.arange(window)) * DT
    scale = np.max(np.abs(expected))
    np.testing.assert_allclose(slope_weights(ages, degree), expected, rtol=1e-11, atol=1e-11 * scale)


def test_matches_a_direct_fit_of_the_last_window_on_real_timestamps():
    """Ring buffer against np.polyfit of the last N (t, q) pairs, with irregular periods and random data."""
    t = irregular_times(120, seed=4)
    rng = np.random.default_rng(5)
    q = np.cumsum(rng.standard_normal((len(t), 3)), 0) * 1e-2
    window, degree = 9, 2
    v_hat, state = velocities(SavitzkyGolay(3, window=window, degree=degree), q, t)
    for i in range(window - 1, len(t)):
        tk = t[i - window + 1 : i + 1] - t[i]
        for j in range(3):
            slope = np.polyder(np.polyfit(tk, q[i - window + 1 : i + 1, j], degree))
            assert v_hat[i, j] == pytest.approx(np.polyval(slope, 0.0), rel=1e-8, abs=1e-10)
    assert state.count == window and state.q.shape == (3, window)


def test_the_start_fits_what_is_there():
    t = np.array([0.0, 0.004, 0.009, 0.013])
    q = np.array([[0.0], [0.01], [0.03], [0.02]])
    v_hat, _ = velocities(SavitzkyGolay(1, window=5, degree=2), q, t, v0=np.array([0.7]))
    assert v_hat[0, 0] == 0.7  # the guess, at the first sample only
    assert v_hat[1, 0] == pytest.approx(0.01 / 0.004)  # two samples: the backward difference
    # three samples: the interpolating parabola's slope at the newest
    parabola = np.polyder(np.polyfit(t[:3], q[:3, 0], 2))
    assert v_hat[2, 0] == pytest.approx(np.polyval(parabola, t[2]))


def test_noise_gain_falls_with_the_window():
    rng = np.random.default_rng(0)
    t = np.arange(2000) * DT
    q = 1e-3 * rng.standard_normal((len(t), 1))
    spread = [np.std(velocities(SavitzkyGolay(1, window=w, degree=1), q, t)[0][200:]) for w in (5, 20, 80)]
    predicted = [1e-3 * np.sqrt(12 / (w * (w**2 - 1))) / DT for w in (5, 20, 80)]  # std of a least-squares slope
    np.testing.assert_allclose(spread, predicted, rtol=0.1)  # falls as N^(-3/2)


def test_window_and_degree_are_checked():
    with pytest.raises(ValueError, match="window must be > degree"):
        SavitzkyGolay(2, window=3, degree=3)
    with pytest.raises(ValueError, match="window must be an integer"):
        SavitzkyGolay(2, window=10.5)
    assert SavitzkyGolay(2, window=21.0, degree=2.0).window == 21  # the command line gives floats


def test_batched_positions_share_the_buffer_times():
    t = irregular_times(50, seed=6)
    q = np.random.default_rng(7).standard_normal((len(t), 2))
    est = SavitzkyGolay(2, window=8, degree=2)
    batch, _ = velocities(est, np.stack((q, 2 * q + 1.0), 1), t)
    single, _ = velocities(est, q, t)
    np.testing.assert_allclose(batch[:, 0], single, rtol=0, atol=1e-12)
    np.testing.assert_allclose(batch[:, 1], 2 * single, rtol=1e-12, atol=1e-12)


def test_registered_with_integer_window_and_degree():
    window, degree = REGISTRY["savitzky-golay"].parameters
    assert window.integer and degree.integer and window.low > degree.high
