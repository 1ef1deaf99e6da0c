"""Offline velocity estimation on logged data: rovo.logs and rovo.observers.whole_log."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest

import rovo
from rovo.logs import Log, LogError, read_log, read_velocities, write_log, write_velocities
from rovo.observers import REGISTRY
from rovo.observers.whole_log import estimate_velocities

K_OBS = [2.0, 1.5]


@pytest.fixture(scope="module")
def model():
    return rovo.models.load("puma560-2dof")


@pytest.fixture(scope="module")
def trace(model):
    """The thesis's tracking run (3.6.5) with the Euler observer, one seed."""
    traj = rovo.sim.trajectories.quintic_test_trajectory()
    return rovo.simulate(
        model,
        rovo.control.ModelBasedTracking(model, [1000, 300], [120, 30]),
        rovo.observers.ReducedOrderObserver(model, K_OBS, "euler"),
        traj,
        dt=0.004,
        duration=6,
        q0=traj(0).q + np.deg2rad([-5, -5]),
        sensor=rovo.PositionSensor(np.deg2rad(0.0818)),
    )


def save_csv(path, t, q, tau):
    """Write a log the way a user would (np.savetxt), independently of rovo.logs."""
    n = q.shape[1]
    header = ",".join(["t"] + [f"q{k}" for k in range(1, n + 1)] + [f"tau{k}" for k in range(1, n + 1)])
    np.savetxt(path, np.column_stack([t, q, tau]), fmt="%.17g", delimiter=",", header=header, comments="")
    return path


@pytest.fixture(scope="module")
def log_path(trace, tmp_path_factory):
    path = tmp_path_factory.mktemp("log") / "run.csv"
    return save_csv(path, trace.t, trace.q_meas[0], trace.tau[0])


@pytest.fixture(scope="module")
def log(log_path, model):
    return read_log(log_path, model.n_dof)


def rms(e):
    return np.sqrt(np.mean(np.square(e), axis=0))


# --- estimation ------------------------------------------------------------


def test_read_log_holds_the_simulated_data(log, trace):
    assert len(log) == trace.t.shape[0] and log.n_dof == 2
    np.testing.assert_array_equal(log.t, trace.t)
    np.testing.assert_array_equal(log.q, trace.q_meas[0])
    np.testing.assert_array_equal(log.tau, trace.tau[0])


def test_observer_reproduces_the_simulation_estimate(model, log, trace):
    v_hat = estimate_velocities(model, log, "observer", K=K_OBS, discretisation="euler")
    assert v_hat.shape == trace.v_hat[0].shape
    np.testing.assert_allclose(v_hat, trace.v_hat[0], rtol=0, atol=1e-9)


def test_observer_beats_the_difference_estimators(model, log, trace):
    v = trace.v[0]
    err = {
        "observer": rms(estimate_velocities(model, log, "observer", K=K_OBS, discretisation="euler") - v),
        "zoh": rms(estimate_velocities(model, log, "observer", K=K_OBS) - v),
        "filtered": rms(estimate_velocities(model, log, "filtered-difference", K_f=20) - v),
        "difference": rms(estimate_velocities(model, log, "difference") - v),
    }
    # Measured: observer ~0.003 rad/s, filtered ~0.06, difference ~0.5 per joint.
    assert np.all(err["observer"] * 5 < err["filtered"]), err
    assert np.all(err["observer"] * 5 < err["difference"]), err
    assert np.all(err["zoh"] * 5 < err["filtered"]), err
    assert np.all(err["filtered"] < err["difference"]), err


@pytest.fixture(scope="module")
def dropped(trace):
    """The log with 30 % of its rows (never row 0) dropped at random: Δ varies from 4 to ~24 ms."""
    N = trace.t.shape[0]
    rng = np.random.default_rng(7)
    keep = np.sort(np.r_[0, rng.choice(np.arange(1, N), size=int(0.7 * (N - 1)), replace=False)])
    return keep, Log(trace.t[keep], trace.q_meas[0][keep], trace.tau[0][keep])


def test_variable_timestamps_give_a_sensible_estimate(model, trace, dropped, tmp_path):
    keep, log = dropped
    dt = np.diff(log.t)
    assert dt.min() == pytest.approx(0.004) and dt.max() > 0.012  # really irregular
    # Through a file, as the CLI does.
    path = tmp_path / "dropped.csv"
    save_csv(path, log.t, log.q, log.tau)
    log = read_log(path, 2)
    v = trace.v[0][keep]
    for disc in ("euler", "zoh"):
        v_hat = estimate_velocities(model, log, "observer", K=K_OBS, discretisation=disc)
        assert v_hat.shape == (keep.size, 2)
        err = rms(v_hat - v)
        assert np.all(err < 0.03), (disc, err)  # < 1.7 deg/s on a motion of up to 75 deg/s
        assert np.all(err * 3 < rms(estimate_velocities(model, log, "filtered-difference", K_f=20) - v))


def test_difference_uses_each_interval(model, dropped):
    _, log = dropped
    v_hat = estimate_velocities(model, log, "difference")
    np.testing.assert_array_equal(v_hat[0], [0.0, 0.0])
    np.testing.assert_allclose(v_hat[1:], np.diff(log.q, axis=0) / np.diff(log.t)[:, None], rtol=1e-12)


def test_estimate_matches_a_manual_streaming_loop(model, dropped):
    _, log = dropped
    obs = rovo.ReducedOrderObserver(model, K_OBS).stream(0.004)
    expected = [obs.reset(log.q[0], [0.1, -0.2])]
    for i in range(1, len(log)):
        expected.append(obs.update(log.q[i], log.tau[i - 1], dt=log.t[i] - log.t[i - 1]))
    v_hat = estimate_velocities(model, log, "observer", K=K_OBS, v0=[0.1, -0.2])
    np.testing.assert_array_equal(v_hat, np.array(expected))


@pytest.mark.parametrize("method, gains", [("observer", {"K": K_OBS}), ("filtered-difference", {"K_f": 20}), ("difference", {})])
def test_row_0_is_v0(model, log, method, gains):
    v_hat = estimate_velocities(model, log, method, v0=[0.3, -0.4], **gains)
    np.testing.assert_array_equal(v_hat[0], [0.3, -0.4])
    np.testing.assert_array_equal(estimate_velocities(model, log, method, **gains)[0], [0.0, 0.0])


# --- option errors ---------------------------------------------------------


@pytest.mark.parametrize(
    "method, gains, words",
    [
        ("observer", {}, "method 'observer' needs K"),
        ("observer", {"K_f": 20}, "method 'observer' needs K"),
        ("observer", {"K": K_OBS, "K_f": 20}, "does not use K_f"),
        ("filtered-difference", {}, "method 'filtered-difference' needs K_f"),
        ("filtered-difference", {"K_f": 20, "K": K_OBS}, "does not use K"),
        ("difference", {"K": K_OBS}, "method 'difference' does not use K"),
        ("difference", {"K_f": 20}, "method 'difference' does not use K_f"),
    ],
)
def test_missing_or_irrelevant_gains(model, log, method, gains, words):
    with pytest.raises(ValueError, match=words):
        estimate_velocities(model, log, method, **gains)


def test_unknown_method_lists_the_methods(model, log):
    with pytest.raises(ValueError) as info:
        estimate_velocities(model, log, "kalman")
    msg = str(info.value)
    assert "'kalman'" in msg and all(m in msg for m in REGISTRY)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"K": [2.0, -1.0]}, "K must be positive"),
        ({"K": [2.0, 1.5, 1.0]}, "K must have 2 entries"),
        ({"K": K_OBS, "discretisation": "rk4"}, "discretisation must be one of"),
        ({"K": K_OBS, "v0": [0.0, np.nan]}, "v0 must be finite"),
        ({"K": K_OBS, "v0": [0.0]}, "v0 must have 2 entries"),
    ],
)
def test_bad_options(model, log, kwargs, words):
    with pytest.raises(ValueError, match=words):
        estimate_velocities(model, log, "observer", **kwargs)


def test_a_long_interval_is_crossed_in_substeps_and_one_too_long_names_the_sample(model):
    """An explicit update meets a 42 ms interval (K * dt = 4.2) in substeps; 2000 s would need more than MAX_SUBSTEPS."""
    t = np.array([0.0, 0.004, 0.008, 0.05, 0.054])
    log = Log(t, np.zeros((5, 2)), np.zeros((5, 2)))
    assert np.all(np.isfinite(estimate_velocities(model, log, "observer", K=[100, 100], discretisation="euler")))
    assert np.all(np.isfinite(estimate_velocities(model, log, "filtered-difference", K_f=50)))
    far = Log(np.array([0.0, 0.004, 0.008, 2000.0, 2000.004]), np.zeros((5, 2)), np.zeros((5, 2)))
    with pytest.raises(ValueError, match=r"sample 3 \(t = 2000 s\).*too long for 65536 substeps"):
        estimate_velocities(model, far, "observer", K=[100, 100], discretisation="euler")
    # ZOH is stable for any gain and interval.
    assert np.all(np.isfinite(estimate_velocities(model, log, "observer", K=[100, 100])))


def test_log_of_another_arm_is_rejected(log):
    servo = rovo.models.load("servo")
    with pytest.raises(ValueError, match="log has 2 joints but the model has 1"):
        estimate_velocities(servo, log, "difference")


# --- writing ---------------------------------------------------------------


def test_log_round_trip(log, tmp_path):
    path = tmp_path / "copy.csv"
    write_log(path, log)
    assert path.read_text().splitlines()[0] == "t,q1,q2,tau1,tau2"
    again = read_log(path, 2)
    for name in ("t", "q", "tau"):
        np.testing.assert_array_equal(getattr(again, name), getattr(log, name))


def test_velocities_round_trip(model, log, tmp_path):
    v_hat = estimate_velocities(model, log, "observer", K=K_OBS)
    path = tmp_path / "v.csv"
    write_velocities(path, log.t, v_hat)
    lines = path.read_text().splitlines()
    assert lines[0] == "t,v1,v2" and len(lines) == len(log) + 1
    t, v = read_velocities(path, 2)
    np.testing.assert_array_equal(t, log.t)
    np.testing.assert_array_equal(v, v_hat)


def test_extra_columns_follow_the_velocities_and_read_back_by_name(tmp_path):
    import csv

    t, v = np.array([0.0, 0.004, 0.008]), np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    path = tmp_path / "v.csv"
    write_velocities(path, t, v, extra={"theta_a9": [1.0, 1.1, 1.2], "theta_payload.m": np.array([0.0, 0.5, 0.25])})
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["t", "v1", "v2", "theta_a9", "theta_payload.m"]
    assert [float(r["theta_payload.m"]) for r in rows] == [0.0, 0.5, 0.25]
    t_read, v_read = read_velocities(path, 2)  # the extra columns are not joints
    np.testing.assert_array_equal(t_read, t)
    np.testing.assert_array_equal(v_read, v)


@pytest.mark.parametrize("extra, words", [
    ({"v3": [0.0, 1.0]}, "not t or v<k>"),
    ({"t": [0.0, 1.0]}, "not t or v<k>"),
    ({"a,b": [0.0, 1.0]}, "without commas"),
    ({"": [0.0, 1.0]}, "non-empty"),
    ({"theta": [0.0, np.inf]}, "theta must be finite"),
    ({"theta": [0.0, 1.0, 2.0]}, r"theta must have shape \(2, n\)"),
])
def test_bad_extra_columns_write_nothing(tmp_path, extra, words):
    with pytest.raises(ValueError, match=words):
        write_velocities(tmp_path / "v.csv", [0.0, 1.0], [[1.0], [2.0]], extra=extra)
    assert list(tmp_path.iterdir()) == []


def test_written_file_has_ordinary_permissions(tmp_path):
    path = tmp_path / "v.csv"
    write_velocities(path, [0.0, 1.0], [[1.0], [2.0]])
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask


def test_write_replaces_an_existing_file(tmp_path):
    path = tmp_path / "v.csv"
    path.write_text("old\n" * 1000)
    write_velocities(path, [0.0, 1.0], [[1.0], [2.0]])
    assert path.read_text() == "t,v1\n0.0,1.0\n1.0,2.0\n"


def test_failed_write_leaves_no_partial_file(tmp_path, monkeypatch):
    path = tmp_path / "v.csv"
    path.write_text("previous\n")

    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(rovo._util.atomic.os, "replace", broken_replace)
    with pytest.raises(LogError, match="v.csv: cannot write"):
        write_velocities(path, np.arange(5.0), np.ones((5, 2)))
    assert path.read_text() == "previous\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.csv"]


@pytest.mark.parametrize(
    "t, v, words",
    [
        ([0.0, 1.0], [[1.0, np.nan], [2.0, 3.0]], "v must be finite"),
        ([0.0, 1.0], [[1.0, 2.0]], r"v must have shape \(2, n\)"),
        ([[0.0, 1.0]], [[1.0], [2.0]], r"t must have shape \(N,\)"),
    ],
)
def test_bad_velocities_write_nothing(tmp_path, t, v, words):
    path = tmp_path / "v.csv"
    with pytest.raises(ValueError, match=words):
        write_velocities(path, t, v)
    assert list(tmp_path.iterdir()) == []


def test_write_to_missing_directory(tmp_path):
    path = tmp_path / "nowhere" / "v.csv"
    with pytest.raises(LogError, match="does not exist"):
        write_velocities(path, [0.0, 1.0], [[1.0], [2.0]])


# --- reading: format latitude ---------------------------------------------


def test_columns_by_name_extra_columns_ignored(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("# tau2, q2 ,t,v_true1,q1,tau1\n2,20,0,9,10,1\n\n4,40,0.5,9,30,3\n")
    log = read_log(path, 2)
    np.testing.assert_array_equal(log.t, [0.0, 0.5])
    np.testing.assert_array_equal(log.q, [[10, 20], [30, 40]])
    np.testing.assert_array_equal(log.tau, [[1, 2], [3, 4]])


def test_log_arrays_are_read_only(log):
    with pytest.raises(ValueError):
        log.q[0, 0] = 1.0


# --- reading: errors -------------------------------------------------------

GOOD_HEADER = "t,q1,q2,tau1,tau2\n"
GOOD_ROWS = "0,0,0,0,0\n0.004,0.1,0.2,1,2\n0.008,0.2,0.4,1,2\n"


@pytest.mark.parametrize(
    "text, words",
    [
        ("t,q1,q2,tau1\n" + "0,0,0,0\n0.004,0,0,0\n", ["missing column tau2"]),
        ("q1,q2,tau1,tau2\n" + "0,0,0,0\n1,1,1,1\n", ["missing column t"]),
        ("t,q1,q2,q3,tau1,tau2,tau3\n" + "0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n", ["wrong number of joints", "model has 2 joints", "log has q1..q3, tau1..tau3", "tau3"]),
        ("t,q1,q2,q3,tau1,tau2\n" + "0,0,0,0,0,0\n1,0,0,0,0,0\n", ["wrong number of joints", "q3"]),
        ("t,q1,tau1\n" + "0,0,0\n1,0,0\n", ["wrong number of joints", "log has 1 joint", "model has 2", "missing column q2"]),
        (GOOD_HEADER + "0,0,0,0,0\n0.004,0.1,abc,1,2\n", ["row 2 (line 3)", "column q2", "non-numeric", "'abc'"]),
        (GOOD_HEADER + "0,0,0,0,0\n0.004,0.1,0.2,,2\n", ["row 2 (line 3)", "column tau1", "empty value"]),
        (GOOD_HEADER + "0,0,0,0,0\n0.004,0.1,0.2,1,nan\n", ["row 2 (line 3)", "column tau2", "non-finite"]),
        (GOOD_HEADER + "0,0,0,0,0\n0.004,inf,0.2,1,2\n", ["row 2 (line 3)", "column q1", "non-finite"]),
        (GOOD_HEADER + "0,0,0,0,0\n", ["1 data row", "at least 2"]),
        (GOOD_HEADER, ["0 data rows", "at least 2"]),
        (GOOD_HEADER + "0,0,0,0,0\n0.004,0,0,0,0\n0.004,0,0,0,0\n", ["row 3 (line 4)", "time does not strictly increase"]),
        (GOOD_HEADER + "0,0,0,0,0\n0.008,0,0,0,0\n0.004,0,0,0,0\n", ["row 3 (line 4)", "time does not strictly increase"]),
        (GOOD_HEADER + "0,0,0,0,0\n0.004,0,0,0\n", ["row 2 (line 3)", "4 fields", "header has 5"]),
        ("t,q1,q1,q2,tau1,tau2\n" + "0,0,0,0,0,0\n1,0,0,0,0,0\n", ["duplicate column q1"]),
        ("t,q0,q1,q2,tau1,tau2\n" + "0,0,0,0,0,0\n1,0,0,0,0,0\n", ["unknown column q0"]),
        ("x,y\n1,2\n3,4\n", ["missing columns t, q1, q2, tau1, tau2"]),
        ("", ["empty"]),
    ],
)
def test_read_errors(tmp_path, text, words):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(LogError) as info:
        read_log(path, 2)
    msg = str(info.value)
    assert msg.startswith(str(path)), msg
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


def test_missing_file(tmp_path):
    path = tmp_path / "absent.csv"
    with pytest.raises(LogError, match=r"absent\.csv: file not found"):
        read_log(path, 2)


def test_log_error_is_a_value_error(tmp_path):
    with pytest.raises(ValueError):
        read_log(tmp_path / "absent.csv", 2)


def test_good_rows_read(tmp_path):
    path = tmp_path / "good.csv"
    path.write_text(GOOD_HEADER + GOOD_ROWS)
    log = read_log(path, 2)
    assert log.q.shape == (3, 2) and log.t[-1] == 0.008


@pytest.mark.parametrize("n_dof", [0, -1, 1.5, "2", True])
def test_bad_n_dof(tmp_path, n_dof):
    path = tmp_path / "good.csv"
    path.write_text(GOOD_HEADER + GOOD_ROWS)
    with pytest.raises(ValueError, match="n_dof must be a positive integer"):
        read_log(path, n_dof)


def test_log_constructor_checks():
    with pytest.raises(ValueError, match="t must strictly increase"):
        Log([0.0, 0.0], np.zeros((2, 1)), np.zeros((2, 1)))
    with pytest.raises(ValueError, match="tau must have the shape of q"):
        Log([0.0, 1.0], np.zeros((2, 2)), np.zeros((2, 1)))
    with pytest.raises(ValueError, match="q must be finite"):
        Log([0.0, 1.0], [[0.0], [np.inf]], np.zeros((2, 1)))
