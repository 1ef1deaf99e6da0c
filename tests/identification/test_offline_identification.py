"""Identification with an offline smoother's derivatives: the same model as with the filter's on an exact-model log, its held-out error reported."""

from __future__ import annotations

import numpy as np
import pytest

import rovo
from rovo.identification.offline_derivatives import identify_offline, offline_derivatives
from rovo.logs.smoothing import smooth
from rovo.studies.excitation import synthesize_logs

PUMA = rovo.models.load("puma560-2dof")


@pytest.fixture(scope="module")
def logs():
    return [s.log for s in synthesize_logs(PUMA, n_logs=2, duration=5.0, rate=250.0, sigma=float(np.deg2rad(0.0818)), seed=5)]


def test_offline_derivatives_replace_only_the_velocity_and_acceleration(logs):
    sm = smooth(logs[0], 8.0)
    (new,) = offline_derivatives([sm], None, "local-polynomial", degree=4, half_width=0.08)
    np.testing.assert_array_equal(new.q, sm.q)
    np.testing.assert_array_equal(new.tau, sm.tau)
    assert new.v.shape == sm.v.shape and new.full[1].shape == sm.full[1].shape
    assert not np.allclose(new.v, sm.v)
    np.testing.assert_allclose(new.v, sm.v, atol=0.05)  # both estimate the same motion


def test_identification_with_offline_derivatives_recovers_the_parameters(logs):
    """As accurate as the filter's derivatives on an exact-model log: parameters and held-out torque."""
    result = identify_offline(PUMA, logs[:1], "base", holdout=logs[1:], method="local-polynomial")
    true = np.asarray(PUMA.theta)
    err = {k: np.abs(r.theta() - true) / np.abs(true) for k, r in (("filter", result.filtered), ("offline", result.offline))}
    assert np.max(err["offline"]) < 2 * np.max(err["filter"]) + 0.02, err
    assert set(result.holdout) == {"filter", "offline"}
    assert np.all(result.holdout["offline"] < 1.2 * result.holdout["filter"] + 1e-3), result.holdout
    assert len(result.report()) == 2 and "against the filter's derivatives" in result.report()[1]
