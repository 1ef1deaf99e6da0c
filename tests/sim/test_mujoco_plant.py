"""MuJoCo as an independent plant: agreement with Pinocchio, closed loops, offline estimation on ERD arms.

MuJoCo's own mass matrix, bias forces and ``qvel`` are the references here:
MuJoCo shares no code with Pinocchio.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("mujoco")

import rovo  # noqa: E402
from rovo.logs import Log, read_velocities, write_log  # noqa: E402
from rovo.models.urdf import example_robot, from_urdf  # noqa: E402

try:
    example_robot("ur5")
except ImportError:  # pragma: no cover
    pytest.skip("example-robot-data is not installed", allow_module_level=True)

from rovo.sim.mujoco_plant import MujocoPlant  # noqa: E402

ARMS = ["ur5", "panda", "kinova", "xarm7", "z1", "talos-left-arm"]


@pytest.mark.parametrize("name", ARMS + ["so101", "ur10", "double-pendulum"])
def test_mujoco_and_pinocchio_describe_the_same_arm(name):
    model = from_urdf(example_robot(name), armature=0.02)
    plant = MujocoPlant(model)
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = model.q_reference + rng.uniform(-0.3, 0.3, model.n_dof)
        v = rng.uniform(-1, 1, model.n_dof)
        np.testing.assert_allclose(plant.mass_matrix(q), model.H(q), atol=1e-9)
        np.testing.assert_allclose(plant.bias(q, v), model.bias(q, v) - model.friction(v), atol=1e-9)
    np.testing.assert_array_equal(plant.mj_model.dof_damping[plant.dof_index], model.damping)


def test_plant_state_matches_a_fine_rk4_of_the_model():
    model = from_urdf(example_robot("panda"), damping=2.0)
    q0, v0 = model.q_reference + 0.1, np.full(7, 0.3)
    tau = model.g(q0) + 0.5
    plant, rk4 = MujocoPlant(model, substeps=20), rovo.RK4Plant(model, substeps=40)
    q_m, v_m, q_r, v_r = q0, v0, q0, v0
    for _ in range(50):  # 0.1 s at 500 Hz
        q_m, v_m = plant.advance(q_m, v_m, tau, 0.002)
        q_r, v_r = rk4.advance(q_r, v_r, tau, 0.002)
    np.testing.assert_allclose(q_m, q_r, atol=2e-4)
    np.testing.assert_allclose(v_m, v_r, atol=5e-3)
    # batched advance equals single runs
    qb, vb = plant.advance(np.stack([q0, q0 + 0.1]), np.stack([v0, -v0]), np.stack([tau, tau]), 0.002)
    q1, v1 = plant.advance(q0 + 0.1, -v0, tau, 0.002)
    np.testing.assert_allclose(qb[1], q1, atol=1e-12)
    np.testing.assert_allclose(vb[1], v1, atol=1e-12)


def test_plant_rejects_bad_input():
    with pytest.raises(ValueError, match="model"):
        MujocoPlant(rovo.models.load("puma560-2dof"))
    model = from_urdf(example_robot("ur5"))
    with pytest.raises(ValueError, match="substeps"):
        MujocoPlant(model, substeps=0)
    with pytest.raises(ValueError, match="integrator"):
        MujocoPlant(model, integrator="leapfrog")


@pytest.mark.slow
def test_urdf_validation_experiment_meets_the_issue():
    """On both arms with MuJoCo as plant: the observer's velocity error is below the filtered
    difference's on every joint, and the loop tracks at least as well with it."""
    from rovo.studies import REGISTRY, urdf_validation

    assert "urdf-validation" in REGISTRY
    result = urdf_validation.run([0])
    payload = result.to_json()
    assert set(payload["methods"]) == {"ur5/observer", "ur5/filtered-difference", "panda/observer", "panda/filtered-difference"}
    for robot in ("ur5", "panda"):
        obs, fd = result.metrics[f"{robot}/observer"], result.metrics[f"{robot}/filtered-difference"]
        assert np.all(obs["vel_est_rms_deg_s"] < fd["vel_est_rms_deg_s"])
        assert np.all(obs["pos_err_mean_deg"] <= 1.02 * fd["pos_err_mean_deg"])
        assert np.mean(obs["pos_err_mean_deg"]) < 0.5 * np.mean(fd["pos_err_mean_deg"])
    assert any("diverges" in f for f in result.findings)


def _mujoco_log(model, path, dt=0.002, duration=3.0):
    """A closed-loop run on MuJoCo (computed torque on a filtered difference), 0.0818 deg noise, as a log."""
    from rovo.control import ComputedTorque
    from rovo.studies.urdf_validation import quintic
    from rovo.observers import FilteredDifference

    q0 = model.q_reference
    amplitude = np.minimum(np.deg2rad(15.0), 0.4 * (model.q_max - q0))
    trace = rovo.simulate(model, ComputedTorque(model, 100.0, 20.0), FilteredDifference(model, 20.0),
                          quintic(q0, amplitude, 1.0), dt=dt, duration=duration, q0=q0, plant=MujocoPlant(model),
                          sensor=rovo.PositionSensor(np.deg2rad(0.0818)))
    write_log(path, Log(trace.t, trace.q_meas[0], trace.tau[0]))
    return trace


@pytest.mark.parametrize("name", ARMS)
def test_estimate_urdf_cli_beats_filtered_difference_2x_on_every_joint(name, tmp_path):
    from typer.testing import CliRunner

    from rovo.cli import app

    urdf = str(example_robot(name))
    model = from_urdf(urdf)
    log = tmp_path / "log.csv"
    trace = _mujoco_log(model, log)
    rms = {}
    for method, gain in (("observer", ["--K", "10"]), ("filtered-difference", ["--Kf", "20"])):
        out = tmp_path / f"{method}.csv"
        res = CliRunner().invoke(app, ["estimate", str(log), "--urdf", urdf, "--method", method, *gain, "-o", str(out)])
        assert res.exit_code == 0, res.output
        t, v = read_velocities(out, model.n_dof)
        skip = int(0.5 / 0.002)
        rms[method] = np.sqrt(np.mean((v[skip:] - trace.v[0, skip:]) ** 2, axis=0))
    ratio = rms["filtered-difference"] / rms["observer"]
    assert np.all(ratio >= 2.0), f"{name}: per-joint ratio {np.round(ratio, 2)}"


def test_estimate_urdf_cli_errors_are_one_line_exit_2(tmp_path):
    from typer.testing import CliRunner

    from rovo.cli import app

    log = tmp_path / "log.csv"
    write_log(log, Log([0.0, 0.002], np.zeros((2, 6)), np.zeros((2, 6))))
    runner = CliRunner()
    cases = [
        (["--urdf", str(tmp_path / "missing.urdf")], "path"),
        (["--urdf", str(example_robot("ur5")), "--damping", "1,2"], "damping"),
        (["--urdf", str(example_robot("ur5")), "--model", "puma560-2dof"], "exactly one"),
        (["--model", "puma560-2dof", "--damping", "1"], "--urdf"),
    ]
    for extra, word in cases:
        res = runner.invoke(app, ["estimate", str(log), *extra, "--K", "10", "-o", str(tmp_path / "o.csv")])
        assert res.exit_code == 2, res.output
        lines = [line for line in res.output.strip().splitlines() if line]
        assert len(lines) == 1 and word in lines[0], res.output
