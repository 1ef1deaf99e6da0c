"""An absurd sample is refused before it touches a streaming estimator's state, and the next valid one goes on as if it had not come.

For every registered estimator, random sequences of valid samples (jittered
periods, smooth positions with noise, torques) get absurd samples mixed in:
periods from 1e-320 to 1e100 s, positions up to 1e300, NaN and infinity in
the positions and torques. Each absurd sample must raise a ``ValueError``
naming its argument; the estimates after it must equal, to the last bit,
those of the same sequence with the absurd samples left out.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rovo
from rovo.observers import REGISTRY, get
from rovo.observers.per_joint import PerJointEstimator

MODEL = rovo.models.load("puma560-2dof-payload")  # the PUMA 2-DOF with its payload mass unknown: every method runs on it
DT = 0.004
#: Parameters for the methods that have required ones.
REQUIRED = {"K": 20.0, "K_f": 20.0, "gamma": 5.0}

ABSURD_DT = [1e-320, 5e-324, 1e-310, 1e-100, 1e-12, 1e8, 1e100, math.inf, math.nan]
ABSURD_VALUE = [1e200, 1e300, -1e300, 6e14, math.nan, math.inf, -math.inf]


def streaming(name: str):
    spec = get(name)
    params = {p.name: REQUIRED[p.name] for p in spec.parameters if p.required}
    return spec.stream(MODEL, dt=DT, **params)


def valid_samples(seed: int, count: int):
    rng = np.random.default_rng(seed)
    t = np.cumsum(DT * (1 + 0.05 * rng.uniform(-1, 1, count)))
    q = np.column_stack([0.5 * np.sin(2 * t), 1.0 + 0.3 * np.cos(3 * t)]) + 1e-3 * rng.standard_normal((count, 2))
    tau = np.column_stack([30 + 5 * np.sin(t), 8 * np.cos(t)])
    dts = np.diff(np.concatenate([[0.0], t]))
    return [(q[i].tolist(), tau[i].tolist(), float(dts[i])) for i in range(count)]


@st.composite
def absurd_sample(draw, valid):
    """An absurd version of a valid sample: one argument replaced; returns ``(sample, the argument's name)``."""
    q, tau, dt = valid
    which = draw(st.sampled_from(["dt", "q", "tau_prev"]))
    if which == "dt":
        return (q, tau, draw(st.sampled_from(ABSURD_DT))), "dt"
    bad = list(q if which == "q" else tau)
    bad[draw(st.integers(0, 1))] = draw(st.sampled_from(ABSURD_VALUE))
    if which == "q":
        return (bad, tau, dt), "q"
    if which == "tau_prev" and bad == tau:
        bad[0] = math.nan
    return (q, bad, dt), "tau_prev"


@st.composite
def sequences(draw):
    """``(valid samples, {index: (absurd sample, argument)})``: absurd samples before some of the valid ones."""
    samples = valid_samples(draw(st.integers(0, 2**16)), draw(st.integers(12, 40)))
    positions = draw(st.lists(st.integers(1, len(samples) - 1), min_size=1, max_size=4, unique=True))
    return samples, {i: draw(absurd_sample(samples[i])) for i in positions}


def run(est, samples, absurd=None):
    """The estimates after every valid sample, feeding the absurd ones first where given (each must be refused)."""
    absurd = absurd or {}
    out = [est.reset(samples[0][0])]
    for i, (q, tau, dt) in enumerate(samples[1:], start=1):
        if i in absurd:
            (bq, btau, bdt), argument = absurd[i]
            with pytest.raises(ValueError) as err:
                est.update(bq, btau, dt=bdt)
            assert argument in str(err.value), (argument, str(err.value))
        out.append(np.array(est.update(q, tau, dt=dt)))
    return np.array(out)


@pytest.mark.parametrize("name", list(REGISTRY))
@settings(max_examples=25, deadline=None)
@given(case=sequences())
def test_an_absurd_sample_is_refused_and_leaves_no_trace(name, case):
    samples, absurd = case
    np.testing.assert_array_equal(run(streaming(name), samples, absurd), run(streaming(name), samples))


@settings(max_examples=25, deadline=None)
@given(case=sequences())
def test_the_per_joint_composite_refuses_before_any_part_moves(case):
    samples, absurd = case

    def composite():
        return PerJointEstimator([(streaming("ekf-disturbance"), (0,)), (streaming("kalman-ca"), (1,))], DT)

    np.testing.assert_array_equal(run(composite(), samples, absurd), run(composite(), samples))


@pytest.mark.parametrize("name", list(REGISTRY))
def test_periods_and_positions_inside_the_limits_are_taken(name):
    """The limits are not tighter than a robot's logs: a 1 ns interval, a long pause, a position of 1e5 rad."""
    est = streaming(name)
    samples = valid_samples(3, 12)
    est.reset(samples[0][0])
    for q, tau, dt in samples[1:6]:
        est.update(q, tau, dt=dt)
    q, tau, _ = samples[6]
    if not get(name).functional.explicit_gains(est.estimator):  # explicit updates refuse long periods by their own rule
        est.update(q, tau, dt=60.0)
    est.update(q, tau, dt=1e-9)
    far = streaming(name)
    far.reset([1e5, -1e5])
    assert np.all(np.isfinite(far.update([1e5 + 1e-3, -1e5], [1.0, 1.0], dt=DT)))


@pytest.mark.parametrize("name, q, dt, argument", [
    ("observer-dob", [0.5, 1.0], 1e-310, "dt"),  # made d_hat infinite, and every later update failed
    ("ekf", [0.5, 1.0], 1e8, "dt"),  # left P's diagonal at -0.5: the kept state was the bad one
    ("kalman-cv", [0.5, 1.0], 1e100, "dt"),  # gave v_var = -inf silently
    ("kalman-ca", [1e200, 1.0], DT, "q"),  # a negative v_var
    ("ekf", [6e14, 1.0], DT, "q"),
    ("savitzky-golay", [0.5, 1.0], 1e8, "dt"),  # numpy's "Singular matrix"
])
def test_the_reported_absurd_samples(name, q, dt, argument):
    est = streaming(name)
    est.reset([0.5, 1.0])
    before = est.update([0.5004, 1.0], [30.0, 8.0], dt=DT)
    with pytest.raises(ValueError, match=rf"^{argument} must"):
        est.update(q, [30.0, 8.0], dt=dt)
    after = est.update([0.5008, 1.0], [30.0, 8.0], dt=DT)
    twin = streaming(name)
    twin.reset([0.5, 1.0])
    np.testing.assert_array_equal(twin.update([0.5004, 1.0], [30.0, 8.0], dt=DT), before)
    np.testing.assert_array_equal(twin.update([0.5008, 1.0], [30.0, 8.0], dt=DT), after)
    variance = getattr(est.estimate, "v_var", None)
    assert variance is None or np.all(variance >= 0)
