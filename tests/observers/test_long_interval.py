"""One long interval (a 5 ms gap at 1 kHz) is handled where it is, by every estimator family, against simulated truth.

The rule (rovo.observers.base): an interval an explicit update does not admit
is crossed in the fewest power-of-two equal substeps that it admits, the
position interpolated linearly and the torque held; every other interval is
one step as before.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import rovo
from rovo.logs import Log
from rovo.models import LinearServo
from rovo.observers import FilteredDifference, LinearFullOrderObserver, LinearReducedOrderObserver
from rovo.observers.base import EXPLICIT_LIMIT
from rovo.observers.whole_log import estimate_log
from rovo.studies.excitation import synthesize_logs

RATE = 1000.0
GAP_ROW = 1500  # the interval before it is 5 ms: four samples dropped
RECOVERED = (0.2, 0.6)  # s after the gap over which the error is compared with the log without the gap

#: Per family, gains whose explicit update admits 1 ms but not 5 ms (k * 5 ms = 2 >= 1.5), or the defaults.
FAMILIES = {
    "filtered-difference": {"K_f": 400.0},
    "observer": {"K": 400.0, "discretisation": "euler"},
    "observer-dob": {"K": 60.0, "K_d": 400.0},
    "adaptive": {"K": 400.0, "gamma": 1e-3, "discretisation": "euler"},
    "difference": {},
    "kalman-cv": {"q_c": 1e3, "sigma": 1e-3},
    "kalman-ca": {"q_c": 1e5, "sigma": 1e-3},
    "levant": {},
    "savitzky-golay": {"window": 15, "degree": 2},
    "high-gain": {"eps": 0.01},
    "ekf": {},
    "ekf-disturbance": {},
}


@pytest.fixture(scope="module")
def excitation():
    model = rovo.models.load("puma560-2dof")
    rec = synthesize_logs(model, n_logs=1, duration=2.5, rate=RATE, seed=23)[0]
    keep = np.r_[0:GAP_ROW - 4, GAP_ROW:len(rec.log)]
    gap = Log(rec.log.t[keep], rec.log.q[keep], rec.log.tau[keep])
    return model, rec, gap, keep


def window(t, t_gap):
    return (t >= t_gap + RECOVERED[0]) & (t < t_gap + RECOVERED[1])


@pytest.mark.parametrize("method", list(FAMILIES))
def test_one_5_ms_gap_gives_estimates_everywhere_and_the_error_recovers(excitation, method):
    model, rec, gap, keep = excitation
    params = FAMILIES[method]
    arm = model if rovo.observers.get(method).needs_model else None
    assert np.diff(gap.t).max() == pytest.approx(0.005, rel=1e-6)
    with_gap = estimate_log(arm, gap, method, **params).v_hat
    without = estimate_log(arm, rec.log, method, **params).v_hat
    assert np.all(np.isfinite(with_gap))
    t_gap = gap.t[GAP_ROW - 4]
    err_gap = with_gap - rec.v[keep]
    err_clean = (without - rec.v)[keep]
    rows = window(gap.t, t_gap)
    rms_gap, rms_clean = (float(np.sqrt(np.mean(e[rows] ** 2))) for e in (err_gap, err_clean))
    assert rms_gap <= 1.1 * rms_clean + 1e-9, (rms_gap, rms_clean)
    # before the gap nothing changed
    np.testing.assert_array_equal(with_gap[:GAP_ROW - 4], without[:GAP_ROW - 4])


def servo_log(rows=2000, rate=RATE):
    """The linear servo m q'' + b q' = u driven along q = sin(2 pi 0.7 t): its log and true velocity."""
    servo = LinearServo()
    m, b = servo.params.m, servo.params.b
    t = np.arange(rows) / rate
    w = 2 * np.pi * 0.7
    q, v, a = np.sin(w * t), w * np.cos(w * t), -w * w * np.sin(w * t)
    return servo, Log(t, q[:, None], (m * a + b * v)[:, None]), v[:, None]


@pytest.mark.parametrize("make", [
    lambda s: LinearFullOrderObserver.from_poles(s, [-450.0, -500.0], discretisation="euler"),
    lambda s: LinearReducedOrderObserver.from_pole(s, -450.0, discretisation="euler"),
], ids=["full-order", "reduced-order"])
def test_the_servo_observers_cross_the_gap_in_substeps(make):
    servo, log, v = servo_log()
    obs = make(servo)
    with pytest.raises(ValueError, match="unstable"):
        obs.check_dt(0.005)
    keep = np.r_[0:996, 1000:len(log)]
    gap = Log(log.t[keep], log.q[keep], log.tau[keep])
    v_hat = estimate_log(servo, gap, obs).v_hat
    assert np.all(np.isfinite(v_hat))
    clean = estimate_log(servo, log, obs).v_hat[keep]
    rows = window(gap.t, gap.t[996])
    assert np.sqrt(np.mean((v_hat - v[keep])[rows] ** 2)) <= 1.1 * np.sqrt(np.mean((clean - v[keep])[rows] ** 2)) + 1e-9


def test_the_rule_is_the_fewest_power_of_two_the_explicit_update_admits():
    fd = FilteredDifference(2, K_f=[400.0, 100.0])
    for dt in (0.001, 0.0037, 0.005, 0.02, 0.3):
        kdt = 400.0 * dt
        m = 1 if kdt < EXPLICIT_LIMIT else 2 ** math.ceil(math.log2(kdt / EXPLICIT_LIMIT) + 1e-12)
        m = m if kdt / m < EXPLICIT_LIMIT else 2 * m
        assert fd.substeps(dt) == m and kdt / m < EXPLICIT_LIMIT and (m == 1 or 2 * kdt / m >= EXPLICIT_LIMIT)
    with pytest.raises(ValueError, match="too long"):
        fd.substeps(1e5)


def test_substeps_are_steps_along_the_line_in_every_form():
    """step_over, the stream's update_over and the whole-log pass give the steps taken by hand along the line."""
    fd = FilteredDifference(2, K_f=[400.0, 100.0])
    q0, q1 = np.array([0.1, -0.2]), np.array([0.13, -0.15])
    state = fd.init(q0, [1.0, 2.0])
    by_hand = state
    for j in (1, 2):
        by_hand, est = fd.step(by_hand, q0 + (q1 - q0) * j / 2, None, 0.0025)
    over, est_over = fd.step_over(state, q1, None, 0.005)
    np.testing.assert_allclose(over.q_f, by_hand.q_f, rtol=0, atol=1e-15)
    np.testing.assert_allclose(est_over.v_hat, est.v_hat, rtol=1e-12)
    stream = fd.stream(0.001)
    stream.reset(q0, [1.0, 2.0])
    np.testing.assert_allclose(stream.update_over(q1, dt=0.005), est.v_hat, rtol=1e-12)
    log = Log(np.array([0.0, 0.005]), np.stack([q0, q1]), np.zeros((2, 2)))
    np.testing.assert_allclose(estimate_log(None, log, fd, v0=[1.0, 2.0]).v_hat[1], est.v_hat, rtol=1e-12)
