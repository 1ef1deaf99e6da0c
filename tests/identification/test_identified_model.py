"""An identified model every estimator can use: Coulomb friction and offsets, model.json, load_identified, full parameters."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
from typer.testing import CliRunner

import rovo
from rovo.cli import app
from rovo.identification import base_parameters, identify, resolve_params
from rovo.studies.excitation import synthesize_logs
from rovo.identification.base_parameters import random_states
from rovo.identification.full_parameters import full_parameters, physical_violations
from rovo.identification.model_file import write_model_file
from rovo.logs.torque_residual import torque_residual
from rovo.models import FrictionOffset, load_identified, with_friction_offset

URDF = rovo.models.urdf_path("puma560-2dof")
ARMATURE = [4.71, 0.83]  # the PUMA's motor inertias (not URDF data)
runner = CliRunner()


@pytest.fixture(scope="module")
def puma():
    return rovo.models.load("puma560-2dof")


def states(model, seed=3):
    return random_states(model, 40, seed)


# --- the model with Coulomb friction and offsets ----------------------------------------


def test_the_regressor_the_inverse_and_the_forward_dynamics_agree(puma):
    model = with_friction_offset(puma).with_theta(np.r_[puma.theta, [5.0, 2.0], [1.5, -0.7]])
    assert model.param_names[-4:] == ("coulomb1", "coulomb2", "offset1", "offset2")
    q, v, a = states(model)
    tau = model.inverse_dynamics(q, v, a)
    expected = puma.inverse_dynamics(q, v, a) + np.array([5.0, 2.0]) * np.tanh(v / 0.05) + np.array([1.5, -0.7])
    np.testing.assert_allclose(tau, expected, rtol=1e-12)
    np.testing.assert_allclose(model.regressor(q, v, a) @ model.theta, tau, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(model.fdyn(q, v, tau), a, atol=1e-10)
    np.testing.assert_allclose(model.fdyn_point(q[0].tolist(), v[0].tolist(), tau[0].tolist()), a[0], atol=1e-10)
    np.testing.assert_allclose(model.friction_slope_point(v[0].tolist()), model.friction_slope(v[0]), rtol=1e-12)
    assert not model.friction_is_linear and model.damping_rate > puma.damping_rate


def test_a_urdf_model_keeps_its_own_coulomb_parameters_and_gains_offsets():
    pytest.importorskip("pinocchio")
    arm = rovo.models.from_urdf(URDF, armature=ARMATURE)
    model = with_friction_offset(arm)
    assert not model.own_coulomb and model.joint_names == ("shoulder", "elbow")
    assert model.param_names == arm.param_names + ("shoulder.offset", "elbow.offset")
    theta = model.theta.copy()
    theta[model.param_names.index("elbow.coulomb")] = 3.0
    theta[model.param_names.index("shoulder.offset")] = -2.0
    model = model.with_theta(theta)
    q, v, a = states(model)
    np.testing.assert_allclose(model.regressor(q, v, a) @ model.theta, model.inverse_dynamics(q, v, a), atol=1e-10)
    np.testing.assert_allclose(model.coulomb, [0.0, 3.0])
    with pytest.raises(ValueError, match="Coulomb parameters of its own"):
        FrictionOffset(arm, coulomb=[1.0, 1.0])
    # what every model declares passes through; the nominal model's own constructors of changed models do not
    assert model.joint_names == arm.joint_names and model.recipe() == model.nominal.recipe()
    assert model.nominal.payload_link == arm.payload_link
    with pytest.raises(AttributeError):
        model.with_payload(1.0, (0.0, 0.0, 0.0))


def test_identification_recovers_coulomb_friction_and_offsets(puma):
    truth = FrictionOffset(puma, coulomb=[5.0, 2.0], offset=[1.5, -0.7])
    log = synthesize_logs(truth, n_logs=1, duration=16.0, seed=1)[0].log
    res = identify(with_friction_offset(puma), log, "coulomb,offset,f1,f2", warn=False)
    truth_values = np.array([5.0, 2.0, 1.5, -0.7, 27.6, 4.54])
    np.testing.assert_allclose(res.estimate, truth_values, rtol=0.05, atol=0.05)
    assert np.all(np.abs(res.estimate - truth_values) < 4 * res.std_error + 0.01)
    assert res.covariance.shape == (6, 6)
    np.testing.assert_allclose(np.sqrt(np.diag(res.covariance)), res.std_error, rtol=1e-12)


# --- base parameters to one full vector -------------------------------------------------


@pytest.fixture(scope="module")
def urdf_base():
    pytest.importorskip("pinocchio")
    model = with_friction_offset(rovo.models.from_urdf(URDF, armature=ARMATURE))
    params = resolve_params(model, "base")
    return model, params, base_parameters(model, params)


def target(model, params, base, scale: float, body: str = "elbow"):
    """Base parameters of a physically consistent arm whose ``body`` is ``scale`` times the nominal one."""
    from rovo.models.urdf import INERTIAL_NAMES

    names = list(model.param_names)
    theta = model.theta.copy()
    theta[[names.index(f"{body}.{p}") for p in INERTIAL_NAMES]] *= scale
    assert not physical_violations(model, theta)
    result = SimpleNamespace(_model=model, params=params, base=base,
                             estimate=base.values(theta[[names.index(p) for p in params]]))
    return theta, result


@pytest.mark.parametrize("scale", [1.05, 3.0, 0.2])
def test_the_full_vector_reproduces_the_base_parameter_torques_and_is_physical(urdf_base, scale):
    model, params, base = urdf_base
    truth, result = target(model, params, base, scale)
    full = full_parameters(result)
    assert full.consistent, full.violations
    q, v, a = states(model, seed=21)  # states the base parameters were not found on
    Y = model.regressor(q, v, a)
    np.testing.assert_allclose(Y @ full.theta, Y @ truth, rtol=0, atol=1e-10 * np.abs(Y @ truth).max())
    names = list(model.param_names)
    assert full.theta[names.index("elbow.m")] > 0 and full.theta[names.index("shoulder.m")] > 0


def test_a_small_change_is_the_least_norm_one_and_a_large_one_needs_the_projection(urdf_base):
    model, params, base = urdf_base
    assert not full_parameters(target(model, params, base, 1.05)[1]).projected
    assert full_parameters(target(model, params, base, 3.0)[1]).projected


# --- identify -> model.json -> load_identified on a URDF arm with unmodelled Coulomb friction ----


@pytest.fixture(scope="module")
def coulomb_arm():
    """Logs of the PUMA URDF arm with Coulomb friction (8, 3 N m) that its nominal model lacks, MuJoCo as the plant."""
    pytest.importorskip("pinocchio")
    try:
        from rovo.sim import MujocoPlant
    except ImportError:
        pytest.skip("MuJoCo is not installed")
    nominal = rovo.models.from_urdf(URDF, armature=ARMATURE)
    truth = rovo.models.from_urdf(URDF, armature=ARMATURE, coulomb=[8.0, 3.0])
    recs = synthesize_logs(truth, n_logs=2, duration=15.0, seed=0, plant=MujocoPlant(truth))
    return nominal, recs[0].log, recs[1].log


def test_identified_model_cuts_the_torque_residual(coulomb_arm, tmp_path):
    nominal, log, held_out = coulomb_arm
    res = identify(with_friction_offset(nominal), log, "base", warn=False)
    path = write_model_file(res, tmp_path)
    model = load_identified(path)
    before = torque_residual(nominal, held_out).fit.rms_error
    after = torque_residual(model, held_out).fit.rms_error
    print(f"held-out torque residual RMS (N m): nominal {before.round(3)}, identified {after.round(3)}, "
          f"reduction {(before / after).round(1)}x")
    assert np.all(after < before / 5), (before, after)
    np.testing.assert_allclose(model.coulomb, [8.0, 3.0], rtol=0.1)
    doc = json.loads(path.read_text())
    assert doc["nominal"]["urdf"] == str(URDF.resolve()) and doc["full_parameters"]["physically_consistent"]
    assert len(doc["covariance"]) == len(res.names)
    # the residual covariance is the process noise the model-based estimators can take
    assert model.torque_noise_cov.shape == (2, 2) and np.all(np.linalg.eigvalsh(model.torque_noise_cov) > 0)
    np.testing.assert_allclose(np.sqrt(np.diag(model.torque_noise_cov)), res.fits[0].rms_error, rtol=1e-12)


# --- the command line --------------------------------------------------------------------------


def test_cli_identify_writes_model_json_that_estimate_and_inspect_use(tmp_path):
    logs = tmp_path / "logs"
    res = runner.invoke(app, ["identify", "--synthesize", "--model", "puma560-2dof", "--out", str(logs), "--logs", "2",
                              "--duration", "12", "--set", "coulomb1=5,offset2=1.5"])
    assert res.exit_code == 0, res.output
    out = tmp_path / "id"
    res = runner.invoke(app, ["identify", str(logs / "excitation_01.csv"), "--model", "puma560-2dof", "--params", "base",
                              "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["model_file"] == str(out / "model.json")
    model = load_identified(out / "model.json")
    assert model.theta[model.param_names.index("coulomb1")] == pytest.approx(5.0, rel=0.05)
    assert model.offset[1] == pytest.approx(1.5, rel=0.05)
    held = logs / "excitation_02.csv"
    res = runner.invoke(app, ["estimate", str(held), "--model-file", str(out / "model.json"), "--K", "20", "-o", str(tmp_path / "v.csv")])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["inspect", str(held), "--model-file", str(out / "model.json"), "--json"])
    identified = [j["torque_residual_relative"] for j in json.loads(res.stdout)["joints"]]
    res = runner.invoke(app, ["inspect", str(held), "--model", "puma560-2dof", "--json"])
    nominal = [j["torque_residual_relative"] for j in json.loads(res.stdout)["joints"]]
    assert all(i < n / 5 for i, n in zip(identified, nominal)), (identified, nominal)


@pytest.mark.parametrize("args, message", [
    (["--model-file", "m.json", "--model", "puma560-2dof"], "give no --model"),
    (["--model-file", "missing.json"], "missing.json: file not found"),
    (["--model-file", "bad.json"], "not a rovo model file"),
])
def test_cli_model_file_errors_are_one_line(args, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "x.csv").write_text("t,q1,q2,tau1,tau2\n0,0,0,0,0\n0.004,0,0,0,0\n")
    (tmp_path / "bad.json").write_text('{"format": "something else"}')
    res = runner.invoke(app, ["estimate", "x.csv", *args, "--method", "difference", "-o", "v.csv"])
    assert res.exit_code == 2, res.output
    assert message in res.output and len(res.output.strip().splitlines()) == 1
