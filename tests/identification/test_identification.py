"""Parameter identification from logs (rovo.identification) and `rovo identify`.

The acceptance checks of the issue: on simulated PUMA 2-DOF logs with the
chapter-3 noise f1, f2 come back within 5 % and a9 within 10 %, and the
reported standard errors cover the true values; on a simulated UR5 log the
identified base parameters predict held-out torques with under 5 % RMS error;
bad logs end in a clear error or warning.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import rovo
from rovo.cli import app
from rovo.identification import IdentificationError, IdentificationWarning, OnlineIdentifier, RecursiveLeastSquares, base_parameters, identify, predict
from rovo.studies.excitation import synthesize_logs
from rovo.identification.batch import _hac
from rovo.logs import Log, LogError, write_log

SEEDS = 8
runner = CliRunner()


@pytest.fixture(scope="module")
def puma():
    return rovo.models.load("puma560-2dof")


@pytest.fixture(scope="module")
def payload():
    return rovo.models.load("puma560-2dof-payload")


@pytest.fixture(scope="module")
def puma_logs(puma):
    """Eight 30 s excitation logs at 250 Hz with the 0.0818° noise (one vectorised run)."""
    return synthesize_logs(puma, n_logs=SEEDS, duration=30.0, seed=0)


@pytest.fixture(scope="module")
def payload_logs(payload):
    return synthesize_logs(payload, n_logs=SEEDS, duration=30.0, seed=100)


def value(model, name):
    return float(model.theta[list(model.param_names).index(name)])


# --- the acceptance checks ---------------------------------------------------


def test_friction_comes_back_within_5_percent_and_is_covered(puma, puma_logs):
    truth = np.array([value(puma, "f1"), value(puma, "f2")])
    z = []
    for rec in puma_logs:
        res = identify(puma, rec.log, ["f1", "f2"], warn=False)
        assert res.names == ("f1", "f2")
        np.testing.assert_allclose(res.estimate, truth, rtol=0.05)
        assert np.all(res.excited) and res.warnings == []
        assert res.condition_number < 10
        z.append((res.estimate - truth) / res.std_error)
    z = np.abs(np.array(z))
    assert np.all(z < 3), z  # every seed within 3 standard errors
    assert np.mean(z < 2) >= 0.75, z  # and about 95 % within 2


def test_payload_mass_comes_back_within_10_percent_and_is_covered(payload, payload_logs):
    truth = value(payload, "a9")
    z = []
    for rec in payload_logs:
        res = identify(payload, rec.log, ["a9"], warn=False)
        assert abs(res.estimate[0] - truth) < 0.10 * truth
        z.append((res.estimate[0] - truth) / res.std_error[0])
    z = np.abs(np.array(z))
    assert np.all(z < 3), z
    assert np.mean(z < 2) >= 0.75, z


def test_true_values_other_than_the_models_come_back(payload):
    """The estimate comes from the data: truth a4 = 30, a8 = 3.5, a9 = 2 against a model holding 27.6, 4.54, 1.25."""
    names = list(payload.param_names)
    theta = payload.theta.copy()
    truth = {"a4": 30.0, "a8": 3.5, "a9": 2.0}
    for k, v in truth.items():
        theta[names.index(k)] = v
    rec = synthesize_logs(payload, n_logs=1, duration=30.0, theta=theta, seed=5)[0]
    res = identify(payload, rec.log, list(truth), warn=False)
    t = np.array(list(truth.values()))
    np.testing.assert_allclose(res.estimate, t, rtol=0.01)
    assert np.all(np.abs(res.estimate - t) < 3 * res.std_error)
    theta_hat = res.theta()
    assert theta_hat[names.index("a9")] == pytest.approx(res.estimate[2])
    assert theta_hat[names.index("a1")] == value(payload, "a1")  # held


def test_several_logs_stack(puma, puma_logs):
    one = identify(puma, puma_logs[0].log, ["f1", "f2"], warn=False)
    three = identify(puma, [r.log for r in puma_logs[:3]], ["f1", "f2"], warn=False)
    assert three.rows > 2.9 * one.rows and len(three.fits) == 3
    assert np.all(three.std_error < one.std_error)


def test_all_parameters_of_the_puma(puma, puma_logs):
    res = identify(puma, [r.log for r in puma_logs[:2]], "all", warn=False)
    assert res.base.full_rank and res.names == tuple(puma.param_names)
    np.testing.assert_allclose(res.estimate, puma.theta, rtol=0.01)
    assert np.all(np.abs(res.estimate - puma.theta) < 4 * res.std_error)


def test_unidentifiable_sets_become_base_combinations(payload, payload_logs):
    """a1..a9 together: a9 enters only through a1, a2, a3, a5, a6, a7 (4.4.1), so 8 combinations."""
    base = base_parameters(payload, payload.param_names)
    assert base.rank == 8 and [payload.param_names[k] for k in base.dependent] == ["a9"]
    assert "a1 + 0.37*a9" in base.labels()
    res = identify(payload, payload_logs[0].log, "all", warn=False)
    assert len(res.names) == 8 and any("a5 + 4.23*a9" == n for n in res.names)
    np.testing.assert_allclose(res.estimate, res.model_value, rtol=0.01)
    assert any("identifiable combinations" in w for w in res.notes)
    with pytest.raises(IdentificationError, match="base combinations"):
        res.theta()


# --- recursive and online forms -----------------------------------------------


def test_recursive_ends_at_the_batch_estimate(puma, puma_logs):
    logs = [r.log for r in puma_logs[:2]]
    batch = identify(puma, logs, ["f1", "f2"], warn=False)
    rec = identify(puma, logs, ["f1", "f2"], method="recursive", warn=False)
    np.testing.assert_allclose(rec.estimate, batch.estimate, rtol=1e-5)
    np.testing.assert_allclose(rec.std_error, batch.std_error, rtol=1e-3)
    assert rec.history.shape == (batch.rows, 2)
    np.testing.assert_allclose(rec.history[-1], rec.estimate)
    forget = identify(puma, logs, ["f1", "f2"], method="recursive", forgetting=0.999, warn=False)
    np.testing.assert_allclose(forget.estimate, batch.estimate, rtol=0.01)
    assert np.all(forget.std_error > batch.std_error)  # it remembers ~1000 samples, not all


def test_rls_equals_least_squares_on_random_rows():
    rng = np.random.default_rng(1)
    Y = rng.normal(size=(300, 2, 4))
    theta = np.array([1.0, -2.0, 0.5, 3.0])
    y = Y @ theta + 0.01 * rng.normal(size=(300, 2))
    rls = RecursiveLeastSquares(4, P0=1e8)
    for Yi, yi in zip(Y, y):
        rls.update(Yi, yi)
    ls = np.linalg.lstsq(Y.reshape(-1, 4), y.reshape(-1), rcond=None)[0]
    np.testing.assert_allclose(rls.theta, ls, rtol=1e-7, atol=1e-9)
    assert rls.count == 300
    with pytest.raises(ValueError, match="forgetting"):
        RecursiveLeastSquares(4, forgetting=1.5)
    with pytest.raises(ValueError, match="finite"):
        rls.update(Y[0], [np.nan, 0.0])


def test_online_identifier_streams_the_log(puma, puma_logs):
    log = puma_logs[0].log
    on = OnlineIdentifier(puma, ["f1", "f2"], dt=0.004)
    for i in range(len(log)):
        est = on.update(log.q[i], log.tau[i - 1] if i else np.zeros(2))
    np.testing.assert_allclose(est, [value(puma, "f1"), value(puma, "f2")], rtol=0.01)
    assert on.delay == pytest.approx(0.104)


def test_hac_is_the_bartlett_sum():
    rng = np.random.default_rng(2)
    S = rng.normal(size=(50, 3))
    M = 4
    ref = S.T @ S
    for lag in range(1, M + 1):
        G = S[lag:].T @ S[:-lag]
        ref += (1 - lag / (M + 1)) * (G + G.T)
    np.testing.assert_allclose(_hac(S, M), ref, rtol=1e-12)


# --- bad logs -------------------------------------------------------------------


def test_a_log_at_rest_warns_that_friction_is_not_excited(puma):
    rest = synthesize_logs(puma, n_logs=1, duration=10.0, amplitude=1e-9)[0].log
    with pytest.warns(IdentificationWarning) as record:
        res = identify(puma, rest, ["f1", "f2"])
    messages = [str(w.message) for w in record]
    assert any(m.startswith("f1 is not excited") for m in messages)
    assert any(m.startswith("f2 is not excited") for m in messages)
    assert not np.any(res.excited)
    assert any("no motion above" in w for w in res.warnings)


def test_a_log_without_any_motion_is_an_error(puma):
    t = np.arange(3000) * 0.004
    still = Log(t, np.full((3000, 2), 0.3), np.zeros((3000, 2)))
    with pytest.raises(IdentificationError, match="do not excite f1"):
        identify(puma, still, ["f1"], cutoff=3.0)


def test_too_short_a_log_is_an_error(puma, puma_logs):
    log = puma_logs[0].log
    short = Log(log.t[:400], log.q[:400], log.tau[:400])
    with pytest.raises(IdentificationError, match="too short: 400 rows"):
        identify(puma, short, ["f1"], cutoff=5.0)


def test_nan_in_a_log_file_is_a_log_error(puma, tmp_path):
    path = tmp_path / "nan.csv"
    rows = "\n".join(f"{0.004 * i},0.1,0.2,{'nan' if i == 7 else 1.0},2.0" for i in range(20))
    path.write_text("t,q1,q2,tau1,tau2\n" + rows + "\n")
    with pytest.raises(LogError, match="row 8.*tau1.*non-finite"):
        identify(puma, path, ["f1"])


def test_unknown_parameter_lists_the_models_parameters(puma, puma_logs):
    with pytest.raises(IdentificationError, match="unknown parameter 'f3'.*h0\\+i_m1, h1"):
        identify(puma, puma_logs[0].log, ["f3"])
    with pytest.raises(IdentificationError, match="given twice"):
        identify(puma, puma_logs[0].log, ["f1", "f1"])
    with pytest.raises(IdentificationError, match="no regressor"):
        identify(rovo.models.load("puma560-3dof-planar"), puma_logs[0].log, ["m1"])


def test_jittered_timestamps_are_resampled(puma, puma_logs):
    log = puma_logs[0].log
    keep = np.ones(len(log), dtype=bool)
    keep[::37] = False  # dropped samples: the period is no longer uniform
    gappy = Log(log.t[keep], log.q[keep], log.tau[keep])
    res = identify(puma, gappy, ["f1", "f2"], warn=False)
    assert any("resampled" in w for w in res.notes)
    np.testing.assert_allclose(res.estimate, [value(puma, "f1"), value(puma, "f2")], rtol=0.01)


# --- URDF: base parameters of the UR5 -------------------------------------------


@pytest.fixture(scope="module")
def ur5():
    pytest.importorskip("pinocchio")
    from rovo.models.urdf import example_robot, from_urdf

    try:
        path = example_robot("ur5")
    except ImportError:
        pytest.skip("example-robot-data is not installed")
    return from_urdf(path, damping=[3.0, 3.0, 2.0, 0.5, 0.5, 0.5])


def _plant(model):
    """MuJoCo's physics when available (an implementation independent of Pinocchio), else rovo's RK4."""
    try:
        from rovo.sim import MujocoPlant

        return MujocoPlant(model, substeps=4, integrator="RK4")
    except ImportError:
        return None


UR5_CENTER = np.array([0.0, -1.2, 1.4, -1.5, -1.57, 0.0])


def test_ur5_base_parameters_predict_held_out_torque(ur5):
    base = base_parameters(ur5, [n for n in ur5.param_names if not n.startswith("payload.")
                                 and not n.endswith((".coulomb", ".armature"))])
    assert base.rank == 42  # 36 inertial combinations of a 6R arm with a vertical first axis + 6 frictions
    recs = synthesize_logs(ur5, n_logs=2, duration=20.0, seed=0, center=UR5_CENTER, amplitude=0.6, plant=_plant(ur5))
    res = identify(ur5, recs[0].log, "base", warn=False)
    assert len(res.names) == 42 and res.condition_number < 1e3
    held_out = predict(res, recs[1].log)[0]
    assert held_out.total_relative_rms_error < 0.05
    assert np.all(held_out.relative_rms_error < 0.05), held_out.relative_rms_error
    z = np.abs(res.estimate - res.model_value) / res.std_error
    assert np.mean(z < 3) > 0.9


def test_ur5_payload_alone(ur5):
    from rovo.models.urdf import payload_parameters

    carried = ur5.with_payload(2.0, com=(0.0, 0.0, 0.05))
    rec = synthesize_logs(carried, n_logs=1, duration=20.0, seed=3, center=UR5_CENTER, amplitude=0.6,
                          plant=_plant(carried))[0]
    res = identify(ur5, rec.log, "payload", warn=False)
    truth = payload_parameters(2.0, (0.0, 0.0, 0.05))
    assert res.names[0] == "payload.m"
    assert res.estimate[0] == pytest.approx(truth[0], rel=0.02)
    assert res.estimate[3] == pytest.approx(truth[3], rel=0.02)  # m c_z


# --- the command line -------------------------------------------------------------


def test_cli_synthesize_then_identify(tmp_path):
    logs = tmp_path / "logs"
    res = runner.invoke(app, ["identify", "--synthesize", "--model", "puma560-2dof-payload", "--out", str(logs),
                              "--logs", "1", "--duration", "16", "--seed", "4", "--set", "a9=1.6"])
    assert res.exit_code == 0, res.output
    truth = json.loads((logs / "truth.json").read_text())
    assert truth["theta"][8] == 1.6
    out = tmp_path / "id"
    res = runner.invoke(app, ["identify", str(logs / "excitation_01.csv"), "--model", "puma560-2dof-payload",
                              "--params", "a9", "--json", "--out", str(out)])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    est = payload["estimates"][0]
    assert est["name"] == "a9" and abs(est["estimate"] - 1.6) < 0.05 * 1.6
    assert est["std_error"] > 0 and payload["condition_number"] >= 1
    assert (out / "identification.json").is_file() and (out / "torque_excitation_01.png").is_file()
    res = runner.invoke(app, ["identify", str(logs / "excitation_01.csv"), "--model", "puma560-2dof-payload",
                              "--params", "a9", "--method", "recursive", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "a9" in res.output and (out / "recursive.png").is_file()


@pytest.mark.parametrize(
    "args, message",
    [
        (["x.csv", "--params", "f1"], "exactly one of --model NAME and --urdf PATH"),
        (["x.csv", "--model", "puma560-2dof", "--urdf", "a.urdf", "--params", "f1"], "exactly one of --model"),
        (["x.csv", "--model", "puma560-2dof"], "--params is required"),
        (["missing.csv", "--model", "puma560-2dof", "--params", "f1"], "missing.csv: file not found"),
        (["x.csv", "--model", "puma560-2dof", "--params", "f1", "--forgetting", "0.9"], "--forgetting applies"),
        (["x.csv", "--model", "puma560-2dof", "--params", "f1", "--seed", "3"], "--seed applies only with --synthesize"),
        (["--synthesize", "--model", "puma560-2dof"], "--synthesize needs --out"),
    ],
)
def test_cli_errors_are_one_line_with_exit_2(args, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "x.csv").write_text("t,q1,q2,tau1,tau2\n0,0,0,0,0\n0.004,0,0,0,0\n")
    res = runner.invoke(app, ["identify", *args])
    assert res.exit_code == 2, res.output
    assert message in res.output and len(res.output.strip().splitlines()) == 1


def test_cli_unknown_parameter(tmp_path, puma_logs):
    path = tmp_path / "log.csv"
    write_log(path, puma_logs[0].log)
    res = runner.invoke(app, ["identify", str(path), "--model", "puma560-2dof", "--params", "f1,mass", "--json"])
    assert res.exit_code == 2 and "unknown parameter 'mass'" in res.output and "f2" in res.output
