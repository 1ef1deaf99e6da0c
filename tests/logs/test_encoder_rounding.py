"""The encoder step found through a CSV's decimal rounding: 12-bit positions written by numpy with %.10g and %.6g."""

from __future__ import annotations

import numpy as np
import pytest

from rovo.logs import read_log
from rovo.logs.encoder import encoder_step, position_noise, printed_digits

STEP = 2 * np.pi / 2**12  # a 12-bit encoder: 0.0015 rad


def quantised_motion(rows=6000, rate=1000.0, seed=4):
    """Three joints on a 12-bit lattice with an offset each: small and large ranges, one far from zero (about 3 rad)."""
    t = np.arange(rows) / rate
    true = np.stack([0.6 * np.sin(2 * np.pi * 0.4 * t) + 0.2,
                     2.9 * np.sin(2 * np.pi * 0.25 * t + 0.5) + 0.1,
                     0.4 * np.cos(2 * np.pi * 0.6 * t) + 2.7], -1)
    noisy = true + 2e-4 * np.random.default_rng(seed).standard_normal(true.shape)
    offset = np.array([0.0, 3.1e-4, -7.7e-4])  # the lattice need not pass through 0
    return t, np.round((noisy - offset) / STEP) * STEP + offset


def written(tmp_path, t, q, fmt):
    """The log written by numpy with ``fmt`` and read back by rovo's CSV reader."""
    n = q.shape[1]
    path = tmp_path / "log.csv"
    header = ",".join(["t"] + [f"q{j + 1}" for j in range(n)] + [f"tau{j + 1}" for j in range(n)])
    np.savetxt(path, np.column_stack([t, q, np.zeros_like(q)]), fmt=fmt, delimiter=",", header=header, comments="")
    return read_log(path, n)


@pytest.mark.parametrize("fmt, digits", [("%.10g", 10), ("%.6g", 6)])
def test_the_12_bit_step_is_found_through_the_csv_rounding(tmp_path, fmt, digits):
    t, q = quantised_motion()
    log = written(tmp_path, t, q, fmt)
    assert np.any(log.q != q)  # the file did round them
    assert printed_digits(log.q[:, 1]) == digits
    found = position_noise(log.q)
    np.testing.assert_allclose(found.step, STEP, rtol=1e-6)
    # the noise is what the exact values give: the rounding is far below a step
    exact = position_noise(q)
    np.testing.assert_allclose(found.sigma_total, exact.sigma_total, rtol=0.01)
    np.testing.assert_array_equal(found.resolved, exact.resolved)


def test_the_far_joint_of_a_10_digit_csv_failed_the_exact_lattice_test(tmp_path):
    """The joint that swings over 3800 counts misses the lattice of its smallest gap by more than the tolerance."""
    t, q = quantised_motion()
    x = written(tmp_path, t, q, "%.10g").q[:, 1]
    u = np.unique(x)
    index = (u - u[0]) / np.diff(u).min()
    assert np.mean(np.abs(index - np.rint(index)) < 1e-3) < 0.99
    assert encoder_step(x) == pytest.approx(STEP, rel=1e-6)


@pytest.mark.parametrize("fmt", ["%.10g", "%.6g"])
def test_continuous_positions_through_a_csv_are_not_taken_for_a_coarse_encoder(tmp_path, fmt):
    t, q = quantised_motion()
    noisy = q + 3e-4 * np.random.default_rng(9).standard_normal(q.shape)
    found = position_noise(written(tmp_path, t, noisy, fmt).q)
    # no step, or at most the print's own resolution (a step of 1e-5 rad or less), never anything near an encoder's
    assert np.all(np.isnan(found.step) | (found.step <= 1.000001e-5)), found.step
    assert encoder_step(noisy[:, 0]) is None and printed_digits(noisy[:, 0]) is None
