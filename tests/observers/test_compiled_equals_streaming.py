"""The compiled whole-log loops (rovo._compiled) give the estimator's stream, set by set, to 1e-12; so does the fallback."""

from __future__ import annotations

import numpy as np
import pytest

from rovo import _compiled
from rovo.observers import get
from rovo.observers.batched import mean_squares, run_batch, run_savitzky_golay

N_DOF = 3


def jittered_log(rows: int, seed: int = 0):
    """Times with ±30 % jitter and one long gap, smooth positions plus noise (rad)."""
    rng = np.random.default_rng(seed)
    dt = 0.004 * (1.0 + 0.3 * rng.uniform(-1, 1, rows - 1))
    dt[rows // 2] = 0.05
    t = np.concatenate([[0.0], np.cumsum(dt)])
    q = np.sin(np.outer(t, [1.0, 2.3, 0.7]) + [0.1, 0.5, 1.0]) + 1e-3 * rng.standard_normal((rows, N_DOF))
    return t, q


#: method, per-joint parameter and P values per joint (a batch), other keywords
CASES = [
    ("filtered-difference", "K_f", [[20.0, 5.0, 25.0], [2.0, 12.0, 1.0]], {}),
    ("kalman-cv", "q_c", [[1.0, 30.0, 1e3], [1e4, 0.1, 5.0]], {"sigma": [1e-3, 2e-3, 5e-4], "quantum": 1e-4}),
    ("kalman-ca", "q_c", [[30.0, 1e4, 1e6], [1.0, 1e8, 300.0]], {"sigma": 1e-3, "quantum": 0.0}),
    ("levant", "L", [[100.0, 10.0, 1e4], [1.0, 1e5, 30.0]], {"order": 2}),
    ("levant", "L", [[10.0, 100.0, 1.0]], {"order": 1}),
    ("levant", "L", [[1e3, 100.0, 1e5]], {"order": 4}),
    ("high-gain", "eps", [[0.02, 0.005, 0.3], [0.1, 0.001, 0.05]], {"order": 2}),
    ("high-gain", "eps", [[0.02, 0.05, 0.3]], {"order": 3}),
]


def streamed(method, t, q, v0=None, **keywords) -> np.ndarray:
    stream = get(method).stream(None, dt=0.004, n_dof=N_DOF, **keywords)
    rows = [stream.reset(q[0], v0)]
    rows += [stream.update(q[i], dt=float(t[i] - t[i - 1])) for i in range(1, len(t))]
    return np.array(rows)


@pytest.fixture(params=[True, False], ids=["compiled", "interpreted"])
def backend(request):
    if request.param and not _compiled.compiled():
        pytest.skip("numba is not installed")
    _compiled.use_compiled(request.param)
    yield request.param
    _compiled.use_compiled(None)


@pytest.mark.parametrize("method, name, values, keywords", CASES)
def test_a_batched_pass_is_each_sets_stream(backend, method, name, values, keywords):
    rows = 400 if backend else 60
    t, q = jittered_log(rows)
    v0 = np.array([0.3, -0.2, 0.1]) if get(method).accepts_v0 else None
    estimator = get(method).build(None, n_dof=N_DOF, **{name: np.array(values)}, **keywords)
    out = run_batch(estimator, t, q, v0=v0)
    assert out.shape == (rows, N_DOF, len(values))
    for p, value in enumerate(values):
        expected = streamed(method, t, q, v0, **{name: value}, **keywords)
        np.testing.assert_allclose(out[:, :, p], expected, rtol=0, atol=1e-12 * max(1.0, np.abs(expected).max()))


def test_the_batched_pass_follows_a_ramp():
    # independent of the code: a noise-free ramp's velocity after the transient is its slope
    t = np.arange(500) * 0.002
    q = np.outer(t, [0.5, -1.0, 2.0])
    for method, name, value in (("kalman-ca", "q_c", 1e3), ("high-gain", "eps", 0.01), ("filtered-difference", "K_f", 50.0)):
        out = run_batch(get(method).build(None, n_dof=3, **{name: np.full((1, 3), value)}), t, q)
        np.testing.assert_allclose(out[-1, :, 0], [0.5, -1.0, 2.0], rtol=1e-6)


@pytest.mark.parametrize("window, degree", [(5, 1), (21, 2), (31, 3), (12, 4)])
def test_savitzky_golay_candidates_are_their_streams(backend, window, degree):
    t, q = jittered_log(200 if backend else 50)
    out = run_savitzky_golay(t, q, [window, 9], [degree, 2])
    for c, (w, d) in enumerate(((window, degree), (9, 2))):
        expected = streamed("savitzky-golay", t, q, window=w, degree=d)
        np.testing.assert_allclose(out[:, :, c], expected, rtol=0, atol=1e-12 * max(1.0, np.abs(expected).max()))


def test_mean_squares_are_the_mean_of_the_squared_differences(backend):
    rng = np.random.default_rng(3)
    out = rng.standard_normal((50, 2, 4))
    v_ref = rng.standard_normal((50, 2))
    rows = rng.uniform(size=50) > 0.3
    out[7, 1, 2] = np.nan
    ms = mean_squares(out, v_ref, rows)
    by_hand = np.array([[np.mean((out[rows, j, p] - v_ref[rows, j]) ** 2) for p in range(4)] for j in range(2)])
    expected = np.where(np.isfinite(by_hand), by_hand, np.inf) if rows[7] else by_hand
    np.testing.assert_allclose(ms, expected, rtol=1e-13)
