"""The truth-free reference's compiled forward fits equal its NumPy form, and the fit's slope is exact on a polynomial."""

from __future__ import annotations

import numpy as np
import pytest

from rovo import _compiled
from rovo.logs import Log
from rovo.tuning import truth_free


def smooth_log(seconds=6.0, rate=250.0, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * rate)) / rate + 1e-4 * rng.uniform(size=int(seconds * rate))
    q = np.stack([np.sin(1.3 * t), 0.5 * np.cos(2.1 * t)], axis=1) + 5e-4 * rng.standard_normal((t.size, 2))
    return Log(t, q, np.zeros_like(q))


def test_compiled_weights_are_the_numpy_weights_and_fit_a_cubic_exactly():
    if not _compiled.compiled():
        pytest.skip("numba is not installed")
    t = np.sort(np.random.default_rng(1).uniform(0, 2, 400))
    usable = np.ones(t.size, dtype=bool)
    usable[::7] = False
    idx, w = truth_free._forward_weights(t, usable, 0.1, 3, 40)
    idx0, w0 = truth_free._forward_weights_numpy(t, usable, 0.1, 3, 40)
    np.testing.assert_array_equal(idx, idx0)
    np.testing.assert_array_equal(np.isnan(w), np.isnan(w0))
    ok = np.isfinite(w[:, 0])
    np.testing.assert_allclose(w[ok], w0[ok], rtol=0, atol=1e-9 * np.abs(w0[ok]).max())
    cubic = 0.3 + 2.0 * t - t**2 + 0.5 * t**3  # a degree-3 fit's slope is exact on it
    slope = np.einsum("nm,nm->n", w[ok], cubic[idx[ok]])
    np.testing.assert_allclose(slope, 2.0 - 2 * t[ok] + 1.5 * t[ok] ** 2, rtol=0, atol=1e-7)


def test_the_compiled_reference_is_the_interpreted_one():
    if not _compiled.compiled():
        pytest.skip("numba is not installed")
    log = smooth_log()
    refs = []
    for choice in (True, False):
        _compiled.use_compiled(choice)
        try:
            refs.append(truth_free.forward_reference(log, [5e-4, 5e-4]))
        finally:
            _compiled.use_compiled(None)
    a, b = refs
    np.testing.assert_array_equal(a.rows, b.rows)
    np.testing.assert_array_equal(a.horizon, b.horizon)
    np.testing.assert_allclose(a.v[a.rows], b.v[b.rows], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.noise_ms, b.noise_ms, rtol=1e-9)
    np.testing.assert_allclose(a.bias_ms, b.bias_ms, rtol=1e-6)
