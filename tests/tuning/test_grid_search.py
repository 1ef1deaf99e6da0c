"""The selection's searches: per joint on a log grid, every joint in one pass, beaten model-based sets stopped early."""

from __future__ import annotations

import numpy as np

import rovo
from rovo.observers.batched import run_batch
from rovo.observers.kalman_kinematic import KalmanCA
from rovo.tuning import grid_search
from rovo.tuning.estimators import rms_per_joint
from rovo.tuning.truth_free import select_estimator


def test_a_per_joint_search_finds_each_joints_own_minimum():
    target = np.array([3e-2, 40.0, 5e4])  # a different optimum per joint, decades apart
    calls = []

    def run(values):  # (P, n) -> (N=1, n, P): the "estimate" is the log distance to the joint's optimum
        calls.append(values.shape)
        return np.log(values / target).T[None]

    value, ms = grid_search.per_joint_search(run, 1e-3, 1e6, 3, lambda out: out[0].T ** 2)
    ratio = (1e6 / 1e-3) ** (1 / (grid_search.COARSE - 1))
    assert np.all(np.abs(np.log(value / target)) <= np.log(ratio) / (grid_search.FINE - 1) + 1e-12)
    np.testing.assert_allclose(ms, np.log(value / target) ** 2)
    assert calls == [(grid_search.COARSE, 3), (grid_search.FINE, 3)]  # two passes, every joint in each


def noisy_log(seed=1, duration=8.0):
    model = rovo.models.load("puma560-2dof")
    from rovo.studies.excitation import synthesize_logs

    (rec,) = synthesize_logs(model, n_logs=1, duration=duration, rate=250.0, seed=seed)
    return model, rec


def test_kalman_ca_is_tuned_per_joint_and_no_worse_than_one_value_for_both():
    model, rec = noisy_log()
    sel = select_estimator(None, rec.log, methods=["kalman-ca"])
    q_c = [c.keywords["q_c"][c.joint] for c in sel.choices]
    truth = rms_per_joint(sel.estimate(rec.log), rec.v, rec.log.t)
    # the one value for every joint that is best against the truth, on the same grid the search tried first
    sigma = sel.choices[0].keywords["sigma"]
    grid = np.geomspace(0.1, 1e9, grid_search.COARSE)
    out = run_batch(KalmanCA(2, q_c=np.repeat(grid[:, None], 2, axis=1), sigma=sigma), rec.log.t, rec.log.q)
    shared = min((rms_per_joint(out[:, :, p], rec.v, rec.log.t) for p in range(grid.size)), key=np.mean)
    assert q_c[0] != q_c[1]
    assert np.mean(truth) <= 1.05 * np.mean(shared)


def test_model_based_sets_beaten_on_the_prefix_do_not_run_on_the_whole_log(monkeypatch):
    model, rec = noisy_log(duration=12.0)  # the prefix (1 s warm-up and 4 s) is less than 60 % of it
    runs = []
    real = grid_search.stream_velocities

    def counted(model, log, method, keywords, start=None):
        runs.append((method, len(log), start is not None))
        return real(model, log, method, keywords, start)

    monkeypatch.setattr(grid_search, "stream_velocities", counted)
    select_estimator(model, rec.log, methods=["kalman-ca", "observer"], n_trials=8)
    prefix = [r for r in runs if r[1] < len(rec.log)]
    whole = [r for r in runs if r[1] == len(rec.log)]
    assert len(prefix) == 9  # the typical value and 8 grid values
    assert 1 <= len(whole) <= 2 and all(r[2] for r in whole)  # at most one per joint, continued from the prefix
