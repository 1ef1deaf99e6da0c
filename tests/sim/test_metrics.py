"""Metrics (SPEC 7) on signals whose answers are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rovo.sim import metrics

DT = 0.001


def _t(duration, dt=DT):
    return np.arange(int(round(duration / dt)) + 1) * dt


def test_sine_mean_abs_rms_max():
    t = _t(11.0)
    A = np.array([2.0, 0.5])
    f = np.array([1.0, 2.5])  # whole periods in [1, 11] s
    x = A * np.sin(2 * np.pi * np.outer(t, f) + 0.3)
    np.testing.assert_allclose(metrics.mean_abs(x, t), 2 * A / np.pi, rtol=1e-3)
    np.testing.assert_allclose(metrics.rms(x, t), A / np.sqrt(2), rtol=1e-3)
    np.testing.assert_allclose(metrics.max_abs(x, t), A, rtol=1e-5)


def test_transient_excluded():
    """The first second is excluded by default (SPEC 7): a spike before t = 1 s changes nothing."""
    t = _t(3.0)
    x = np.ones((len(t), 1))
    x[t < 1.0 - 1e-9] = 100.0
    assert metrics.mean_abs(x, t)[0] == pytest.approx(1.0)
    assert metrics.max_abs(x, t)[0] == pytest.approx(1.0)
    assert metrics.rms(x, t)[0] == pytest.approx(1.0)
    assert metrics.max_abs(x, t, t_from=0.0)[0] == pytest.approx(100.0)
    with pytest.raises(ValueError, match="t_from"):
        metrics.mean_abs(x, t, t_from=5.0)


def test_metrics_batched():
    t = _t(2.0)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(3, len(t), 2))
    out = metrics.rms(x, t)
    assert out.shape == (3, 2)
    for b in range(3):
        np.testing.assert_allclose(out[b], metrics.rms(x[b], t), rtol=1e-14)


@pytest.mark.parametrize("a", [2.0, 5.0, 13.0])
def test_first_order_rise_and_settling(a):
    t = _t(5.0)
    q0, q1 = 0.3, -0.9  # a downward step, to check the direction handling
    q = (q0 + (q1 - q0) * (1 - np.exp(-a * t)))[:, None]
    assert abs(metrics.rise_time(t, q, q0, q1)[0] - math.log(9) / a) <= DT
    assert abs(metrics.settling_time(t, q, q0, q1)[0] - math.log(50) / a) <= DT
    assert abs(metrics.settling_time(t, q, q0, q1, band=0.05)[0] - math.log(20) / a) <= DT
    assert metrics.overshoot(q, q0, q1)[0] == 0.0


def test_never_reached_or_never_settled_is_nan():
    t = _t(1.0)
    q = (0.5 * (1 - np.exp(-2 * t)))[:, None]  # only reaches ~43 % of a step to 1
    assert np.isnan(metrics.rise_time(t, q, 0.0, 1.0)[0])
    assert np.isnan(metrics.settling_time(t, q, 0.0, 1.0)[0])


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.6])
def test_second_order_overshoot(zeta):
    wn = 8.0
    t = _t(6.0, dt=1e-4)
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    q0, q1 = 0.2, 0.7
    q = np.stack((q0 + (q1 - q0) * y, q1 - (q1 - q0) * y), -1)  # joint 2 steps the other way
    expected_pct = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    got = metrics.overshoot(q, np.array([q0, q1]), np.array([q1, q0]))
    np.testing.assert_allclose(100 * got / (q1 - q0), expected_pct, rtol=1e-4)
    # settling time of the envelope: inside the +-2 % band after at most ln(50/sqrt(1-z^2))/(z wn)
    ts = metrics.settling_time(t, q[:, :1], q0, q1)[0]
    assert ts <= math.log(50 / math.sqrt(1 - zeta**2)) / (zeta * wn) + 1e-4


def _bump(t):
    """A slow 20 N m torque swing that is flat at both ends of the record."""
    return 20 * np.exp(-(((t - 3.0) / 0.8) ** 2))


def test_chatter_of_50hz_component():
    t = _t(6.0)
    A = np.array([3.0, 0.7])
    tau = _bump(t)[:, None] + A * np.sin(2 * np.pi * 50 * t)[:, None]
    np.testing.assert_allclose(metrics.chatter(tau, t, DT), A, rtol=0.01)


def test_chatter_of_slow_signal_is_zero():
    t = _t(6.0)
    tau = np.stack((_bump(t), 5 + 0 * t), -1)
    assert np.all(metrics.chatter(tau, t, DT) < 1e-3)


@pytest.mark.parametrize("A", [0.0, 0.7, 3.0])
def test_chatter_of_slow_sine_plus_50hz(A):
    t = _t(6.0)
    tau = (20 * np.sin(2 * np.pi * 0.5 * t) + A * np.sin(2 * np.pi * 50 * t))[:, None]
    got = metrics.chatter(tau, t, DT)[0]
    assert abs(got - A) < 0.01 * 20 + 0.01 * A


def test_chatter_cutoff_checked():
    t = _t(2.0, dt=0.05)
    with pytest.raises(ValueError, match="cutoff_hz"):
        metrics.chatter(np.zeros((len(t), 1)), t, 0.05)  # Nyquist 10 Hz = cutoff
