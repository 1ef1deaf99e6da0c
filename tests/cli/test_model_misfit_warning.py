"""rovo estimate listens to the log: a model-based method warns when the model misses the logged torque."""

import numpy as np
import pytest

import rovo
from rovo.logs import Log
from rovo.logs.csv import write_log
from rovo.logs.torque_residual import POOR_FIT, poorly_explained_joints

PUMA = rovo.models.load("puma560-2dof")


def _motion(seconds=6.0, dt=0.004):
    t = np.arange(int(seconds / dt)) * dt
    q = np.column_stack([0.6 * np.sin(1.3 * t), 0.8 + 0.7 * np.sin(0.9 * t + 0.4)])
    v = np.column_stack([0.78 * np.cos(1.3 * t), 0.63 * np.cos(0.9 * t + 0.4)])
    a = np.column_stack([-1.014 * np.sin(1.3 * t), -0.567 * np.sin(0.9 * t + 0.4)])
    return t, q, PUMA.inverse_dynamics(q, v, a)


def test_an_exact_model_explains_its_log():
    t, q, tau = _motion()
    assert poorly_explained_joints(PUMA, Log(t, q, tau)) == {}


def test_a_torque_the_model_misses_by_a_third_is_found_on_that_joint():
    t, q, tau = _motion()
    tau = tau * np.array([1.0, 1.5])  # joint 2's torque is 1.5x the model's: the model misses 0.5/1.5 of it
    missed = poorly_explained_joints(PUMA, Log(t, q, tau))
    assert list(missed) == [1]
    assert missed[1] == pytest.approx(1 / 3, rel=0.05)
    assert poorly_explained_joints(PUMA, Log(t, q, tau), limit=0.4) == {}


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("logs")
    t, q, tau = _motion()
    write_log(folder / "exact.csv", Log(t, q, tau))
    write_log(folder / "wrong.csv", Log(t, q, tau * np.array([1.0, 1.5])))
    return folder


@pytest.mark.parametrize("method, cure", [("observer", "--method ekf-disturbance or observer-dob"),
                                          ("observer-dob", "its disturbance state absorbs part of it")])
def test_a_model_based_estimate_warns_naming_the_joint_and_the_cure(logs, tmp_path, rovo_cli, method, cure):
    run = rovo_cli("estimate", logs / "wrong.csv", "--model", "puma560-2dof", "--method", method, "--K", "20",
                   "-o", tmp_path / "v.csv")
    assert run.returncode == 0, run.stderr
    assert f"misses more than {100 * POOR_FIT:.0f} % of the logged torque" in run.stderr
    assert "joint 2 33 %" in run.stderr and "joint 1" not in run.stderr
    assert "rovo identify" in run.stderr and cure in run.stderr


def test_no_warning_for_an_exact_model_nor_for_a_model_free_method(logs, tmp_path, rovo_cli):
    exact = rovo_cli("estimate", logs / "exact.csv", "--model", "puma560-2dof", "--method", "observer", "--K", "20",
                     "-o", tmp_path / "a.csv")
    free = rovo_cli("estimate", logs / "wrong.csv", "--model", "puma560-2dof", "--method", "kalman-ca",
                    "-o", tmp_path / "b.csv")
    assert exact.returncode == 0 and free.returncode == 0, exact.stderr + free.stderr
    assert "misses" not in exact.stderr and "misses" not in free.stderr
