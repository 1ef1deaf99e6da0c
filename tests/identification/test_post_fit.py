"""The work after the fit: the projection's exact constraint Jacobian, rounding-level friction, the figures' envelopes."""

from __future__ import annotations

import numpy as np
import pytest

from rovo.identification.figures import envelope, torque_figure
from rovo.identification.full_parameters import (ROUNDOFF, _bodies, _consistency_constraint, physical_violations,
                                                 pseudo_inertia)


def test_envelope_keeps_every_bin_extreme_in_order():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5, 1.5, 21_003))
    y = np.cumsum(rng.standard_normal(t.size))
    te, ye = envelope(t, y, bins=500)
    assert te.size < t.size / 10 and np.all(np.diff(te) > 0)
    index = np.searchsorted(t, te)
    assert np.array_equal(t[index], te) and np.array_equal(y[index], ye)  # samples of the series itself
    k = t.size // 500
    for start in range(0, (t.size // k) * k, k):  # each run's minimum and maximum are drawn
        run = y[start:start + k]
        assert run.min() in ye[(index >= start) & (index < start + k)]
        assert run.max() in ye[(index >= start) & (index < start + k)]
    assert np.array_equal(envelope(t[:800], y[:800], bins=500)[1], y[:800])  # short: whole


def test_torque_figure_of_a_long_log_draws_its_extremes():
    from types import SimpleNamespace

    import matplotlib.pyplot as plt

    t = np.arange(21_000) * 1e-3
    measured = np.column_stack([np.sin(t), np.cos(3 * t)])
    measured[12_345, 0] = 5.0  # a spike one sample wide
    predicted = 0.9 * measured
    fit = SimpleNamespace(t=t, measured=measured, predicted=predicted, name="log", relative_rms_error=np.array([0.1, 0.1]))
    fig = torque_figure(fit)
    line = fig.axes[0].get_lines()[0]
    assert line.get_ydata().max() == 5.0 and line.get_xdata().size < 5000
    plt.close(fig)


@pytest.fixture(scope="module")
def panda():
    pytest.importorskip("pinocchio")
    from rovo.models import load_urdf, with_friction_offset

    return with_friction_offset(load_urdf("panda"))


def test_constraint_jacobian_matches_finite_differences(panda):
    rng = np.random.default_rng(0)
    nominal = np.asarray(panda.theta, dtype=float)
    names = list(panda.param_names)
    friction = [k for k, n in enumerate(names) if n.endswith(".damping")]
    T = rng.standard_normal((nominal.size, 6)) * 0.05  # an affine theta(x) = nominal + T x
    constraint = _consistency_constraint(panda, nominal, friction, lambda x: nominal + T @ x, T)
    x = 0.3 * rng.standard_normal(6)
    h = 1e-6
    numeric = np.column_stack([(constraint["fun"](x + h * e) - constraint["fun"](x - h * e)) / (2 * h) for e in np.eye(6)])
    assert np.allclose(constraint["jac"](x), numeric, rtol=1e-5, atol=1e-8)
    lowest = [np.linalg.eigvalsh(pseudo_inertia((nominal + T @ x)[idx]))[0] for _, idx in _bodies(panda)]
    floors = [1e-3 * np.linalg.eigvalsh(pseudo_inertia(nominal[idx]))[0] for _, idx in _bodies(panda)]
    assert np.allclose(constraint["fun"](x)[:len(lowest)], np.subtract(lowest, floors))


def test_friction_at_zero_up_to_rounding_is_no_violation(panda):
    theta = np.asarray(panda.theta, dtype=float).copy()
    k = list(panda.param_names).index(f"{panda.joint_names[0]}.damping")
    theta[k] = -1e-17  # a level held at 0, mapped through the base parameters
    assert physical_violations(panda, theta) == []
    theta[k] = -10 * ROUNDOFF
    assert any(".damping" in v for v in physical_violations(panda, theta))


def test_a_log_split_at_gaps_is_one_figure_of_its_pieces(tmp_path):
    from types import SimpleNamespace

    from rovo.identification.figures import per_log, write_figures
    from rovo.logs.torque_residual import Fit

    rng = np.random.default_rng(1)

    def piece(name, start, n):
        t = start + np.arange(n) * 1e-3
        measured = rng.standard_normal((n, 2))
        return Fit(name, t, measured, measured + 0.1 * rng.standard_normal((n, 2)))

    pieces = [piece("run.csv rows 1-300", 0.0, 300), piece("run.csv rows 306-700", 0.305, 395), piece("run.csv rows 709-900", 0.708, 192)]
    other = piece("other.csv", 0.0, 200)
    (name, joined), (other_name, alone) = per_log(pieces + [other])
    assert (name, other_name) == ("run.csv", "other.csv") and alone is other
    assert np.isnan(joined.measured[:, 0]).sum() == 2 and joined.t.size == 300 + 395 + 192 + 2
    everything = np.concatenate([p.measured - p.predicted for p in pieces])
    rms = np.sqrt(np.mean(everything**2, axis=0)) / np.sqrt(np.mean(np.concatenate([p.measured for p in pieces])**2, axis=0))
    assert np.allclose(joined.relative_rms_error, rms)
    result = SimpleNamespace(fits=pieces + [other], history=None)
    assert sorted(p.name for p in write_figures(result, tmp_path)) == ["torque_other.png", "torque_run.png"]


def test_one_projection_per_result_and_estimate(monkeypatch):
    from rovo.identification import full_parameters as module

    class Result:
        def __init__(self, estimate):
            self.estimate = estimate

    calls = []
    monkeypatch.setattr(module, "_project", lambda r: calls.append(r) or object())
    a, b = Result(np.array([1.0, 2.0])), Result(np.array([1.0, 2.0]))
    first = module.full_parameters(a)
    assert module.full_parameters(a) is first and len(calls) == 1
    assert module.full_parameters(b) is not first and len(calls) == 2  # another result
    b.estimate = np.array([1.0, 3.0])
    module.full_parameters(b)
    assert len(calls) == 3  # its estimate changed
