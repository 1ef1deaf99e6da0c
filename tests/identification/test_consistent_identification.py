"""Physically consistent identification through a transmission: simulated truth, the log-Cholesky map, the real TX40."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import rovo
import rovo.datasets
from rovo.cli import app
from rovo.datasets.cases import make_case
from rovo.identification.consistent import identify_consistent, predict_consistent
from rovo.identification.log_cholesky import body_parameters, regular_prior, upper_factor
from rovo.logs import Log
from rovo.logs.csv import write_log
from rovo.logs.torque_residual import torque_residual
from rovo.models.transmission import load_transmission
from rovo.models.transmission_arm import TransmissionArm, bodies_from_urdf

URDF = rovo.datasets.path("staubli-tx40", "urdf")
TRANSMISSION = rovo.datasets.path("staubli-tx40", "transmission")
#: The issue's bounds on the holdout RMS torque error (joints 1-4, joints 5-6).
BOUNDS = np.array([0.15, 0.15, 0.15, 0.15, 0.30, 0.30])


def _pseudo_inertia(pi):
    """Written out here (not the library's): J = [[tr(I)/2 1 - I, mc], [mc^T, m]]."""
    I = np.array([[pi[4], pi[5], pi[7]], [pi[5], pi[6], pi[8]], [pi[7], pi[8], pi[9]]])
    J = np.zeros((4, 4))
    J[:3, :3] = 0.5 * np.trace(I) * np.eye(3) - I
    J[:3, 3] = J[3, :3] = pi[1:4]
    J[3, 3] = pi[0]
    return J


def _bodies(model):
    names = list(model.param_names)
    keys = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
    return {j: np.array([model.theta[names.index(f"{j}.{k}")] for k in keys]) for j in model.joint_names}


def test_log_cholesky_coordinates_give_the_prior_at_zero_and_consistent_bodies_everywhere():
    prior, changed = regular_prior([2.0, 0.02, -0.01, 0.1, 0.03, 0.001, 0.04, -0.002, 0.001, 0.02])
    assert not changed
    U0 = upper_factor(_pseudo_inertia(prior))
    np.testing.assert_allclose(body_parameters(U0, np.zeros(10)), prior, rtol=1e-12, atol=1e-15)
    rng = np.random.default_rng(0)
    for _ in range(50):
        assert np.linalg.eigvalsh(_pseudo_inertia(body_parameters(U0, rng.normal(scale=2.0, size=10))))[0] > 0
    # the TX40's link 6: a point mass of 0.2 kg at z = 0.042 m (its inertia about the origin is m c^2 off its axis)
    point, changed = regular_prior([0.2, 0, 0, 0.0084, 0.2 * 0.042**2, 0, 0.2 * 0.042**2, 0, 0, 0])
    assert changed and np.linalg.eigvalsh(_pseudo_inertia(point))[0] > 0 and point[0] == 0.2
    with pytest.raises(ValueError, match="not physical"):
        regular_prior([0.2, 0, 0, 0.0084, 0, 0, 0, 0, 0, 0])


def _motion(t, phase):
    """A sum of sines per joint (0.2-1.6 Hz): positions, velocities, accelerations."""
    freqs = np.array([0.2, 0.7, 1.6])
    amps = np.array([0.6, 0.25, 0.08])
    arg = 2 * np.pi * freqs[None, :, None] * t[:, None, None] + phase[None, :, :]
    w = 2 * np.pi * freqs[None, :, None]
    q = np.sum(amps[None, :, None] * np.sin(arg), axis=1)
    v = np.sum(amps[None, :, None] * w * np.cos(arg), axis=1)
    a = -np.sum(amps[None, :, None] * w**2 * np.sin(arg), axis=1)
    return q, v, a


@pytest.fixture(scope="module")
def simulated():
    """A TX40 with known drive parameters and bodies unlike the URDF's, its torque on two motions (0.02 N m noise)."""
    nominal = TransmissionArm(bodies_from_urdf(URDF), load_transmission(TRANSMISSION))
    theta = nominal.theta.copy()
    names = list(nominal.param_names)
    for k, joint in enumerate(nominal.joint_names[:5]):  # each body scaled as a whole stays consistent
        idx = [names.index(f"{joint}.{p}") for p in ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")]
        theta[idx] *= 1.0 + 0.25 * (-1) ** k
    drive = {"rotor_inertia": [0.6, 0.5, 0.09, 0.03, 0.03, 0.01], "viscous": [8, 5, 2, 1, 1.3, 0.6],
             "coulomb": [6, 8, 6, 2.5, 2.6, 2.4]}
    for kind, values in drive.items():
        for k, value in enumerate(values):
            theta[names.index(f"motor{k + 1}.{kind}")] = value
    for k, value in enumerate([0.3, 1.0, 0.5, -0.2, 0.05, 0.1]):
        theta[names.index(f"joint_{k + 1}.offset")] = value
    truth = nominal.with_theta(theta)
    rng = np.random.default_rng(5)
    logs = []
    t = np.arange(6000) / 1000.0
    for seed in (1, 2):
        q, v, a = _motion(t, np.random.default_rng(seed).uniform(0, 2 * np.pi, (3, 6)))
        tau = truth.inverse_dynamics(q, v, a) + 0.02 * rng.standard_normal(q.shape)
        logs.append(Log(t, q, tau))
    # an impossible arm: 3 N m s/rad taken off joint 3 (uncoupled) leaves its motor a viscous coefficient of -1
    negative = logs[0].tau.copy()
    negative[:, 2] -= 3.0 * _motion(t, np.random.default_rng(1).uniform(0, 2 * np.pi, (3, 6)))[1][:, 2]
    return nominal, truth, logs + [Log(t, logs[0].q, negative)]


def test_a_simulated_arm_is_identified_consistently_and_predicts_another_motion(simulated):
    nominal, truth, (fit_log, held_log, _) = simulated
    result = identify_consistent(nominal, fit_log, cutoff=10.0, warn=False)
    model = result.model
    assert result.consistent
    for joint, pi in _bodies(model).items():
        assert np.linalg.eigvalsh(_pseudo_inertia(pi))[0] > 0, joint
    np.testing.assert_allclose(model.viscous, truth.viscous, rtol=0.05)
    np.testing.assert_allclose(model.coulomb, truth.coulomb, rtol=0.05)
    np.testing.assert_allclose(model.offset, truth.offset, rtol=0, atol=0.05)
    (held,) = predict_consistent(result, held_log)
    assert np.all(held.relative_rms_error < 0.03), held.relative_rms_error
    # the identified model's own inverse dynamics (not the regressor) explains the held-out torque as well
    residual = torque_residual(model, held_log, cutoff=10.0).fit
    assert np.all(residual.relative_rms_error < 0.03), residual.relative_rms_error


def test_the_fit_reports_what_it_constrained(simulated):
    nominal, _, (_, _, negative) = simulated
    result = identify_consistent(nominal, negative, cutoff=10.0, warn=False)
    assert any("joint_6" in c and "singular" in c for c in result.constrained)  # the URDF's point-mass link 6
    assert "motor3.viscous held at 0, the least value a physical drive allows" in result.constrained
    assert result.model.viscous[2] == pytest.approx(0.0, abs=1e-9) and result.consistent


def test_a_model_without_a_transmission_is_refused():
    with pytest.raises(ValueError, match="TransmissionArm"):
        identify_consistent(rovo.models.load("puma560-2dof"), Log(np.arange(10.0), np.zeros((10, 2)), np.zeros((10, 2))))


@pytest.fixture(scope="module")
def halves(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tx40")
    case = make_case(rate=1000.0)
    write_log(folder / "first.csv", case.first.log)
    write_log(folder / "second.csv", case.second.log)
    slow = make_case(rate=250.0)
    write_log(folder / "first250.csv", slow.first.log)
    write_log(folder / "second250.csv", slow.second.log)
    return folder, case


def test_the_tx40_identifies_consistently_within_the_issues_bounds(halves):
    """rovo identify on the first half with the shipped URDF and transmission, held out on the second (1 kHz)."""
    folder, case = halves
    out = folder / "identified"
    res = CliRunner().invoke(app, ["identify", str(folder / "first.csv"), "--urdf", str(URDF), "--transmission",
                                   str(TRANSMISSION), "--holdout", str(folder / "second.csv"), "--cutoff", "20",
                                   "--out", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    model = rovo.models.load_identified(out / "model.json")
    assert isinstance(model, TransmissionArm) and model.transmission.coupled
    for joint, pi in _bodies(model).items():
        assert np.linalg.eigvalsh(_pseudo_inertia(pi))[0] > 0, joint
    assert np.all(model.rotor_inertia >= 0) and np.all(model.viscous >= 0) and np.all(model.coulomb >= 0)
    error = torque_residual(model, case.second.log, cutoff=20.0).fit.relative_rms_error
    assert np.all(error <= BOUNDS), error
    doc = json.loads((out / "model.json").read_text())
    assert doc["full_parameters"]["physically_consistent"] and doc["transmission"]["couplings"]


def test_an_unfit_model_is_not_written_without_force(halves):
    """The least-squares fit without the transmission (250 Hz): inconsistent bodies, and poor on the held-out half's wrist."""
    folder, _ = halves
    args = ["identify", str(folder / "first250.csv"), "--urdf", str(URDF), "--armature", "0.01", "--params", "base",
            "--holdout", str(folder / "second250.csv"), "--cutoff", "20", "--quiet"]
    res = CliRunner().invoke(app, [*args, "--out", str(folder / "refused")])
    assert res.exit_code == 2
    assert "not written" in res.output and "--force" in res.output and "joint_5" in res.output
    assert not (folder / "refused").exists()
    res = CliRunner().invoke(app, [*args, "--out", str(folder / "forced"), "--force"])
    assert res.exit_code == 0, res.output
    assert (folder / "forced" / "model.json").is_file()


def test_transmission_options_are_checked(halves, tmp_path):
    folder, _ = halves
    base = ["identify", str(folder / "first.csv"), "--urdf", str(URDF), "--transmission", str(TRANSMISSION)]
    res = CliRunner().invoke(app, [*base, "--params", "base"])
    assert res.exit_code == 2 and "--params does not apply with --transmission" in res.output
    bad = tmp_path / "t.json"
    bad.write_text('{"ratios": [32, 32, 45, -48, 45]}')
    res = CliRunner().invoke(app, ["identify", str(folder / "first.csv"), "--urdf", str(URDF), "--transmission", str(bad)])
    assert res.exit_code == 2 and "has 5 joints" in res.output
    res = CliRunner().invoke(app, ["inspect", str(folder / "first.csv"), "--model", "puma560-2dof", "--transmission",
                                   str(TRANSMISSION)])
    assert res.exit_code == 2 and "--transmission applies to a URDF arm" in res.output


def test_the_model_file_keeps_the_transmission_and_is_checked_when_read(simulated, tmp_path):
    from rovo.identification.model_file import write_model_file

    nominal, truth, (fit_log, held_log, _) = simulated
    result = identify_consistent(nominal, fit_log, cutoff=10.0, warn=False)
    path = write_model_file(result, tmp_path)
    model = rovo.models.load_identified(path)
    np.testing.assert_array_equal(model.theta, result.model.theta)
    np.testing.assert_array_equal(model.transmission.R, truth.transmission.R)
    q, v = held_log.q[::500], np.gradient(held_log.q, 1e-3, axis=0)[::500]
    np.testing.assert_allclose(model.fdyn(q, v, held_log.tau[::500]), result.model.fdyn(q, v, held_log.tau[::500]))
    assert model.torque_noise_cov.shape == (6, 6)
    doc = json.loads(path.read_text())
    doc["transmission"]["couplings"][0]["motor"] = 9
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"transmission: couplings\[0\]\.motor"):
        rovo.models.load_identified(path)
    doc = json.loads(path.read_text())
    doc["transmission"]["couplings"][0]["motor"] = 6
    doc["theta"]["motor2.coulomb"] = -1.0
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"motor2.coulomb = -1 must be >= 0"):
        rovo.models.load_identified(path)
