"""The chapter-3 studies against the thesis's tables and claims (SPEC 6)."""

from __future__ import annotations

import numpy as np
import pytest

from rovo.studies import REGISTRY, get
from rovo.studies.thesis import hardware_gains, pd_step, step_size, tracking
from rovo.studies.result import ThesisValue


@pytest.fixture(scope="module")
def tracking_result():
    return tracking.run([0, 1])


def _thesis(result, method, metric) -> np.ndarray:
    (value,) = [v for v in result.thesis if v.method == method and v.metric == metric]
    return np.array(value.values)


def test_tracking_observer_error_small_and_far_below_computed_torque(tracking_result):
    r = tracking_result
    obs = r.metrics["observer"]["pos_err_mean_deg"]
    ct = r.metrics["computed-torque"]["pos_err_mean_deg"]
    assert np.all(obs <= 0.05)
    assert np.all(ct / obs >= 10)


def test_tracking_computed_torque_within_factor_two_of_table_3_2(tracking_result):
    r = tracking_result
    for metric in ("pos_err_mean_deg", "vel_err_mean_deg_s"):
        ratio = r.median("computed-torque", metric) / _thesis(r, "computed-torque", metric)
        assert np.all((ratio > 0.5) & (ratio < 2.0)), (metric, ratio)


def test_tracking_observer_within_factor_two_of_table_3_3(tracking_result):
    r = tracking_result
    for metric in ("pos_err_mean_deg", "vel_err_mean_deg_s"):
        ratio = r.median("observer", metric) / _thesis(r, "observer", metric)
        assert np.all((ratio > 0.5) & (ratio < 2.0)), (metric, ratio)


def test_tracking_batch_rows_equal_single_runs(tracking_result):
    single = tracking.run([1])
    for method, table in single.metrics.items():
        for metric, values in table.items():
            np.testing.assert_allclose(values[0], tracking_result.metrics[method][metric][1], rtol=1e-10)


def test_pd_step_observer_settles_faster():
    r = pd_step.run([0, 1, 2])
    assert np.all(r.metrics["observer-pd"]["settling_time_s"] < r.metrics["filtered-pd"]["settling_time_s"])
    # both responses reach the set point with little overshoot (PD + exact gravity compensation)
    for method in r.metrics:
        assert np.all(r.metrics[method]["overshoot_deg"] < 2.0)
        assert np.all(r.metrics[method]["pos_err_max_deg"] < 1.0)


def test_step_size_smaller_error_at_quarter_millisecond():
    r = step_size.run([0])
    coarse = r.metrics["dt-4ms"]["vel_est_rms_run_deg_s"]
    fine = r.metrics["dt-0.25ms"]["vel_est_rms_run_deg_s"]
    # Euler's error is O(dt): a 16x shorter step must cut the error several-fold
    assert np.all(fine * 3 < coarse)


def test_hardware_gains_stay_below_one_degree():
    r = hardware_gains.run([0])
    assert set(r.metrics) == {"p2p-3.7.1", "tracking-3.7.2", "adaptive-4.5"}
    for method in r.metrics:
        assert np.all(r.metrics[method]["pos_err_max_deg"] < 1.0)
        assert np.all(np.abs(r.traces[method].tau) <= np.array([156.0, 63.3]) + 1e-12)
    a9 = r.metrics["adaptive-4.5"]["a9_final_kg"][0, 0]
    assert 0.0 <= a9 <= 5.0


def test_registry_and_json_shape(tracking_result):
    assert list(REGISTRY) == ["pd-step", "tracking", "step-size", "hardware-gains", "adaptive", "adaptive-noise", "servo", "force", "urdf-validation", "fair-comparison", "estimators"]
    # rovo run all: every study but the estimator benchmark, which runs by its name
    from rovo.studies import ALL

    assert ALL == tuple(name for name in REGISTRY if name != "estimators")
    with pytest.raises(ValueError, match="experiment must be one of"):
        get("nope")
    payload = tracking_result.to_json(1)
    assert payload["experiment"] == "tracking" and payload["seed"] == 1
    assert set(payload["methods"]) == {"computed-torque", "observer"}
    for metrics in payload["methods"].values():
        assert all(len(v) == 2 for v in metrics.values())
    assert all(isinstance(v, ThesisValue) for v in tracking_result.thesis)
