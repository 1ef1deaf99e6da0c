"""Desired trajectories (SPEC 5): the quintic test trajectory (3.10) against Table 3.1, steps, held set points."""

from __future__ import annotations

import numpy as np
import pytest

from rovo.sim.trajectories import HeldSetPoints, Step, quintic_test_trajectory

TRAJ = quintic_test_trajectory()
T = np.linspace(0.0, 6.0, 60001)  # 0.1 ms grid
REF = TRAJ(T)


def _printed_310(t):
    """(3.10a, b) exactly as printed, in degrees, zeta = 6 - t for 3 < t <= 6."""
    s = np.where(t > 3, 6 - t, t)
    q1 = -2.232 * s**5 + 16.74 * s**4 - 33.51 * s**3 + 0.1333 * s**2 + 90
    q2 = 2.963 * s**5 - 22.22 * s**4 + 44.44 * s**3
    return np.stack((q1, q2), -1)


def test_quintic_equals_printed_polynomials():
    assert REF.q.shape == (len(T), 2)
    np.testing.assert_allclose(np.rad2deg(REF.q), _printed_310(T), rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize(
    "field, expected",
    [("q", (90.0, 120.0)), ("v", (56.3, 75.0)), ("a", (57.8, 77.0))],
    ids=["q_max_deg", "qdot_max_deg_s", "qddot_max_deg_s2"],
)
def test_quintic_table_3_1(field, expected):
    got = np.max(np.abs(np.rad2deg(getattr(REF, field))), axis=0)
    np.testing.assert_allclose(got, expected, rtol=5e-3)


def test_quintic_start_end_and_midpoint():
    ends = TRAJ(np.array([0.0, 3.0, 6.0]))
    np.testing.assert_allclose(np.rad2deg(ends.q[0]), [90.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(np.rad2deg(ends.q[1]), [0.0, 120.0], atol=0.1)  # printed 4-digit coefficients
    np.testing.assert_allclose(ends.q[2], ends.q[0], atol=1e-14)
    np.testing.assert_allclose(ends.v[[0, 2]], 0.0, atol=1e-14)
    # the printed 0.1333 t^2 term leaves q1'' = 0.2666 deg/s^2 at the ends
    np.testing.assert_allclose(np.rad2deg(ends.a[[0, 2]]), [[0.2666, 0.0], [0.2666, 0.0]], atol=1e-12)


def test_quintic_continuous_at_3s():
    eps = 1e-9
    left, right = TRAJ(np.array([3.0 - eps])), TRAJ(np.array([3.0 + eps]))
    np.testing.assert_allclose(left.q, right.q, atol=1e-9)
    # velocity crosses zero at the turn; the rounded coefficients leave ~0.12 deg/s each side
    assert np.max(np.abs(np.rad2deg(left.v - right.v))) < 0.5
    assert np.max(np.abs(np.rad2deg(left.v))) < 0.25
    np.testing.assert_allclose(left.a, right.a, atol=1e-7)


def test_quintic_derivatives_match_finite_differences():
    h = T[1] - T[0]
    inner = (np.abs(T - 3.0) > 2 * h) & (T > 2 * h) & (T < 6.0 - 2 * h)
    dq = np.gradient(REF.q, h, axis=0)
    dv = np.gradient(REF.v, h, axis=0)
    np.testing.assert_allclose(REF.v[inner], dq[inner], atol=1e-7)
    np.testing.assert_allclose(REF.a[inner], dv[inner], atol=1e-6)


def test_quintic_rests_outside_0_6():
    t = np.array([-1.0, -0.1, 6.1, 10.0])
    ref = TRAJ(t)
    np.testing.assert_allclose(ref.q, np.broadcast_to(np.deg2rad([90.0, 0.0]), (4, 2)), atol=1e-14)
    np.testing.assert_array_equal(ref.v, 0.0)
    np.testing.assert_array_equal(ref.a, 0.0)


def test_quintic_symmetric_about_3s():
    t = np.linspace(0, 3, 301)
    a, b = TRAJ(t), TRAJ(6.0 - t)
    np.testing.assert_allclose(a.q, b.q, atol=1e-14)
    np.testing.assert_allclose(a.v[1:-1], -b.v[1:-1], atol=1e-14)
    np.testing.assert_allclose(a.a, b.a, atol=1e-14)


def test_step():
    step = Step(np.array([0.5, -0.25]))
    t = np.linspace(0, 2, 11)
    ref = step(t)
    assert ref.q.shape == (11, 2)
    np.testing.assert_array_equal(ref.q, np.broadcast_to([0.5, -0.25], (11, 2)))
    np.testing.assert_array_equal(ref.v, 0.0)
    np.testing.assert_array_equal(ref.a, 0.0)
    with pytest.raises(ValueError, match="q_d"):
        Step(np.array([np.nan, 0.0]))


def test_held_set_points_hold_for_12ms():
    held = HeldSetPoints(TRAJ)  # 12 ms default (3.5.2)
    assert held.period == 0.012
    dt = 0.001
    t = np.arange(0, 6001) * dt  # 1 ms samples
    ref = held(t)
    k = np.arange(len(t)) // 12  # samples 12k .. 12k+11 share set point k
    expected = TRAJ(k * 0.012)
    for field in ("q", "v", "a"):
        np.testing.assert_allclose(getattr(ref, field), getattr(expected, field), rtol=0, atol=1e-15)
    # the held value changes exactly every 12 samples while the trajectory moves
    changes = np.flatnonzero(np.any(np.diff(ref.q, axis=0) != 0, axis=1)) + 1
    assert np.all(changes % 12 == 0)
    assert len(changes) == 500  # every boundary in (0, 6] s


def test_held_set_points_period_validated():
    with pytest.raises(ValueError, match="period"):
        HeldSetPoints(TRAJ, period=0.0)
