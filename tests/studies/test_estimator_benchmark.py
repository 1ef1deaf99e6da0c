"""The estimator benchmark: its lag and artefact functions, its logs, and the reduced study (rovo run estimators)."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("optuna")

from rovo.logs.artefacts import add_logging_artefacts  # noqa: E402
from rovo.studies.benchmark import QUICK, lag  # noqa: E402
from rovo.studies.benchmark.arms import get_arm, perturb_plant  # noqa: E402
from rovo.studies.benchmark.conditions import CONDITIONS  # noqa: E402
from rovo.studies.benchmark.motions import benchmark_motion  # noqa: E402
from rovo.studies.benchmark.protocol import README_ROW  # noqa: E402
from rovo.studies.benchmark.simulation import bench_log  # noqa: E402
from rovo.studies import REGISTRY as EXPERIMENTS  # noqa: E402
from rovo.observers import REGISTRY  # noqa: E402


def _signal(t):
    return np.sin(2 * np.pi * 0.7 * t) + 0.5 * np.sin(2 * np.pi * 1.9 * t + 1.0)


# ----------------------------------------------------------------------------- lag


@pytest.mark.parametrize("delay", [0.0, 0.0073, -0.004, 0.0305])
def test_lag_recovers_a_known_delay_through_noise(delay):
    t = np.arange(0.0, 5.0, 0.001)
    noise = 0.3 * np.random.default_rng(0).standard_normal(t.size)
    assert abs(lag(t, _signal(t - delay), _signal(t)) - delay) < 5e-5  # noise-free: to the parabola, 1/20 sample
    assert abs(lag(t, _signal(t - delay) + noise, _signal(t)) - delay) < 6e-4


def test_lag_on_irregular_times_per_joint_and_of_a_still_joint():
    t = np.sort(np.random.default_rng(1).uniform(0.0, 5.0, 3000))
    truth = np.c_[_signal(t), _signal(t), np.zeros_like(t)]
    est = np.c_[_signal(t - 0.01), _signal(t - 0.02), np.zeros_like(t)]
    d = lag(t, est, truth)
    np.testing.assert_allclose(d[:2], [0.01, 0.02], atol=5e-4)
    assert np.isnan(d[2])
    with pytest.raises(ValueError, match="twice max_lag"):
        lag(t[:100], est[:100], truth[:100], max_lag=0.2)


# ----------------------------------------------------------------------------- artefacts


def test_the_logging_artefacts_condition_uses_the_one_generator_and_its_truth_aligns():
    """The benchmark's logs with artefacts are rovo.logs.artefacts' (repeats, gaps, jitter), the truth at the rows' ticks."""
    cond = CONDITIONS["logging-artefacts"]
    clean, art = bench_log("puma560-2dof", CONDITIONS["exact"], 250.0, 1), bench_log("puma560-2dof", cond, 250.0, 1)
    expect = add_logging_artefacts(clean.log, np.random.default_rng([1, 14]), jitter=0.05, repeat_fraction=0.06,
                                   gap_fraction=0.07, gap_ticks=(2, 3))
    np.testing.assert_array_equal(art.log.t, expect.log.t)
    np.testing.assert_array_equal(art.log.q, expect.log.q)
    np.testing.assert_array_equal(art.v_true, clean.v_true[expect.ticks])


# ----------------------------------------------------------------------------- motions, plants, logs


def test_motion_is_consistent_and_inside_its_amplitude():
    m = benchmark_motion([0.7, 1.0], 0.5, np.eye(2), seed=4, duration=5.0)
    t = np.arange(0.0, 5.0, 1e-4)
    ref = m(t)
    np.testing.assert_allclose(np.gradient(ref.q, t, axis=0)[1:-1], ref.v[1:-1], atol=1e-5)
    np.testing.assert_allclose(np.gradient(ref.v, t, axis=0)[1:-1], ref.a[1:-1], atol=5e-3)
    assert np.all(np.abs(ref.q - m.center) <= 0.5 + 1e-12)
    rests = (t > m.moves[0][1]) & (t < m.moves[1][0])
    assert np.allclose(ref.v[rests], 0.0)  # the collision happens at rest
    on = m.disturbance(t)
    assert np.all(on[(t >= m.collision[0]) & (t < m.collision[1])] != 0) and np.all(on[t < m.collision[0]] == 0)


def test_perturbed_plant_differs_reproducibly():
    arm = get_arm("puma560-2dof")
    q = np.array([0.7, 1.0])
    plants = [arm.plant() for _ in range(3)]
    perturb_plant(plants[1], np.random.default_rng(2))
    perturb_plant(plants[2], np.random.default_rng(2))
    np.testing.assert_allclose(plants[0].mass_matrix(q), arm.model().H(q), atol=1e-9)
    assert not np.allclose(plants[1].mass_matrix(q), plants[0].mass_matrix(q), rtol=1e-3)
    np.testing.assert_array_equal(plants[1].mass_matrix(q), plants[2].mass_matrix(q))


def test_logs_share_runs_and_hide_the_collision():
    exact = bench_log("puma560-2dof", CONDITIONS["exact"], 250.0, 1, duration=4.0)
    art = bench_log("puma560-2dof", CONDITIONS["logging-artefacts"], 250.0, 1, duration=4.0)
    wrong = bench_log("puma560-2dof", CONDITIONS["model-error"], 250.0, 1, duration=4.0)
    assert art.log.t.size < exact.log.t.size and np.all(np.isin(art.t_true, exact.t_true))
    # the logged torque of the exact condition is what the controller applied: no collision in it, while
    # the model-error condition adds its offset
    model = get_arm("puma560-2dof").model()
    tau_max = np.asarray(model.tau_max)
    offset = np.mean(wrong.log.tau - exact.log.tau, axis=0)
    assert np.all(np.abs(np.abs(offset) / tau_max - 0.01) < 0.01)


# ----------------------------------------------------------------------------- the reduced study


@pytest.fixture(scope="module")
def quick():
    """The reduced study, run once for the tests marked slow below (about a minute of CPU time)."""
    from rovo.studies import estimators

    warnings = []
    cpu = time.process_time()
    result = estimators.run([0], config=QUICK, warn=warnings.append)  # one process: its CPU time is the study's
    return result, time.process_time() - cpu, warnings


def _row(result, condition, method):
    return result.metrics[f"puma560-2dof/{condition}/250Hz/{method}"]


@pytest.mark.slow
def test_quick_study_runs_within_a_minute(quick):
    # CPU time, not wall time: on a shared machine the wall time measures the other users' load
    assert QUICK.workers == 1
    assert quick[1] < 60.0, f"the reduced benchmark took {quick[1]:.0f} s of CPU time"


@pytest.mark.slow
def test_every_registered_method_is_scored_or_its_skip_is_reported(quick):
    result, _, warnings = quick
    for name in REGISTRY:
        scored = f"puma560-2dof/exact/250Hz/{name}" in result.metrics
        reported = any(w.startswith(f"estimators: {name} not run on puma560-2dof") for w in warnings)
        assert scored != reported, name


@pytest.mark.slow
def test_exact_model_a_model_based_method_beats_the_plain_difference(quick):
    result = quick[0]
    observer = _row(result, "exact", "observer")["rms_deg_s"]
    difference = _row(result, "exact", "difference")["rms_deg_s"]
    assert np.all(observer < 0.5 * difference)
    # and the difference's lag is its half sample, the filtered difference's its filter's 1/K_f
    assert np.all(np.abs(_row(result, "exact", "difference")["lag_ms"] - 2.0) < 1.0)


@pytest.mark.slow
def test_tuned_beats_untuned_on_the_tuning_log(quick):
    result = quick[0]
    for condition in QUICK.conditions:
        tuned = _row(result, condition, "observer")["tuning_rms_deg_s"]
        readme = _row(result, condition, README_ROW)["tuning_rms_deg_s"]
        assert tuned <= readme, condition


@pytest.mark.slow
def test_tables_ratios_and_json(quick, tmp_path):
    result = quick[0]
    titles = [t.title for t in result.tables]
    assert any(t.startswith("All scenarios") for t in titles)
    assert sum(t.startswith("puma560-2dof, ") for t in titles) == len(QUICK.conditions)
    for condition in QUICK.conditions:
        rows = [v for k, v in result.metrics.items() if k.startswith(f"puma560-2dof/{condition}/")]
        assert min(float(r["ratio_to_best"][0, 0]) for r in rows) == 1.0
        assert all(r["rms_deg_s"].shape == (1, 2) and r["lag_ms"].shape == (1, 2) for r in rows)
    payload = json.loads(json.dumps(result.to_json()))
    assert payload["experiment"] == "estimators" and payload["seed"] == 0
    assert len(payload["methods"]["puma560-2dof/exact/250Hz/observer"]["rms_deg_s"]) == 2
    from rovo.report.run_folder import write_run

    report = write_run([result], tmp_path)
    md = (tmp_path / "report.md").read_text()
    assert "All scenarios" in md and "| observer |" in md
    for name in ("noise_sweep.png", "model_error_sweep.png", "pareto.png", "ratios.png"):
        assert (tmp_path / "estimators" / name).stat().st_size > 1000
    assert report.exists()


def test_registered_as_an_experiment():
    assert "estimators" in EXPERIMENTS


@pytest.mark.parametrize("module", ["rovo.studies.benchmark.tables", "rovo.studies.benchmark.figures", "rovo.studies.estimators"])
def test_every_module_imports_first(module):
    import subprocess
    import sys

    subprocess.run([sys.executable, "-c", f"import {module}"], check=True)
