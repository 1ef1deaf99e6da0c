"""A model file is checked when it is read, and a model along the log it is used on.

``model.json`` may be edited by hand or come from elsewhere: every value of
``theta`` must be a finite number (not NaN, Infinity, 1e999, null, true, a
string or a list), every key must be there, the arm must be physical (its
mass matrix positive definite, friction and motor inertia >= 0); a model
whose mass matrix stops being positive definite where the log goes is
refused by the model-based estimators. Each case is one line naming the key.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import rovo
from rovo.logs import Log, write_log
from rovo.models import load_identified, with_friction_offset
from rovo.models.identified import FORMAT

PUMA = rovo.models.load("puma560-2dof")


def _document(**theta_changes) -> dict:
    model = with_friction_offset(PUMA)
    theta = dict(zip(model.param_names, np.asarray(model.theta).tolist()))
    theta.update(theta_changes)
    return {"format": FORMAT, "nominal": {"model": "puma560-2dof"}, "coulomb_velocity": 0.05, "theta": theta,
            "residual_covariance": [[1.0, 0.0], [0.0, 0.5]]}


def _write(path, document=None, text=None):
    path.write_text(text if text is not None else json.dumps(document))
    return path


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    t = np.arange(300) * 0.004
    q = np.column_stack([0.8 + 0.5 * np.sin(t), 1.0 + 2.1 * np.sin(0.5 * t)])  # joint 2 reaches 3.1 rad
    tau = PUMA.inverse_dynamics(q, np.gradient(q, t, axis=0), np.zeros_like(q))
    path = tmp_path_factory.mktemp("log") / "log.csv"
    write_log(path, Log(t, q, tau))
    return path


def test_a_good_file_loads(tmp_path):
    model = load_identified(_write(tmp_path / "model.json", _document()))
    np.testing.assert_allclose(model.H(PUMA.q_reference), PUMA.H(PUMA.q_reference))
    np.testing.assert_array_equal(model.torque_noise_cov, [[1.0, 0.0], [0.0, 0.5]])


@pytest.mark.parametrize("raw", ["NaN", "Infinity", "-Infinity", "1e999", "null", "true", '"٦"', "[1, 2]", '"20"'])
def test_a_theta_value_that_is_not_a_finite_number_is_refused_naming_it(tmp_path, raw):
    text = json.dumps(_document(h1="PLACEHOLDER")).replace('"PLACEHOLDER"', raw)
    with pytest.raises(ValueError, match=r"theta\['h1'\] must be|not a readable JSON file of finite numbers"):
        load_identified(_write(tmp_path / "model.json", text=text))


@pytest.mark.parametrize("key", ["theta", "nominal", "coulomb_velocity", "residual_covariance"])
def test_a_missing_key_is_named(tmp_path, key):
    document = _document()
    del document[key]
    with pytest.raises(ValueError, match=f"the key '{key}' is missing"):
        load_identified(_write(tmp_path / "model.json", document))


@pytest.mark.parametrize("changes, words", [
    ({"h0+i_m1": -5.0}, "not positive definite at the reference configuration"),  # H indefinite
    ({name: 0.0 for name in PUMA.param_names}, "not positive definite"),  # all zero: H = 0
    ({"f2": -1.1}, "f2 = -1.1 must be >= 0"),  # negative damping
    ({"coulomb1": -0.5}, "coulomb1 = -0.5 must be >= 0"),
])
def test_an_impossible_arm_is_refused(tmp_path, changes, words):
    with pytest.raises(ValueError, match="theta describes an impossible arm") as err:
        load_identified(_write(tmp_path / "model.json", _document(**changes)))
    assert words in str(err.value)


@pytest.mark.parametrize("cov", [[[1.0, 2.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, -1.0]], [[1.0]], [[1.0, None], [0.0, 1.0]]])
def test_a_residual_covariance_that_is_not_one_is_refused(tmp_path, cov):
    document = _document()
    document["residual_covariance"] = cov
    with pytest.raises(ValueError, match="residual_covariance"):
        load_identified(_write(tmp_path / "model.json", document))


@pytest.mark.parametrize("method", ["observer", "ekf"])
def test_the_cli_refuses_a_bad_file_in_one_line(tmp_path, log, method, rovo_cli, cli_error):
    bad = _write(tmp_path / "model.json", _document(**{"h0+i_m1": -5.0}))
    cli_error(rovo_cli("estimate", log, "--model-file", bad, "--method", method, "--param", "K=20" if method == "observer"
                       else "sigma_tau=1", "-o", tmp_path / "v.csv"), "theta describes an impossible arm")
    nan = _write(tmp_path / "nan.json", text=json.dumps(_document(h1="X")).replace('"X"', "NaN"))
    cli_error(rovo_cli("estimate", log, "--model-file", nan, "--method", "ekf", "-o", tmp_path / "v.csv"), "NaN")
    assert not (tmp_path / "v.csv").exists()


def test_a_model_that_is_not_physical_along_the_log_is_refused(tmp_path, log, rovo_cli, cli_error):
    """Physical at the reference (q2 = 60 deg) but with a Coriolis coefficient that makes H indefinite near q2 = pi."""
    path = _write(tmp_path / "model.json", _document(h1=5.0))
    model = load_identified(path)  # fine where the file is checked
    with pytest.raises(ValueError, match=r"not physical along the log: its mass matrix H\(q\) is not positive definite at row"):
        rovo.estimate(model, rovo.read_log(log, 2), method="ekf")
    cli_error(rovo_cli("estimate", log, "--model-file", path, "--method", "observer", "--K", "20", "-o", tmp_path / "v.csv"),
              "not physical along the log")
    v = rovo.estimate(model, rovo.read_log(log, 2), method="kalman-ca")  # a model-free method does not use it
    assert np.all(np.isfinite(v))


def test_the_adaptive_observer_on_a_model_without_unknowns_and_from_a_singular_start(tmp_path, rovo_cli, cli_error):
    t = np.arange(100) * 0.004
    three = rovo.models.load("puma560-3dof-planar")
    q3 = np.column_stack([0.3 + 0.1 * np.sin(t), 1.5 + 0.1 * t, 0.2 * np.cos(t)])
    log3 = tmp_path / "log3.csv"
    write_log(log3, Log(t, q3, three.g(q3)))
    cli_error(rovo_cli("estimate", log3, "--model", "puma560-3dof-planar", "--method", "adaptive", "--K", "20",
                       "--param", "gamma=5", "-o", tmp_path / "v.csv"), "has no unknown parameters to adapt")
    two = rovo.models.load("two-link-point-mass")
    q2 = np.column_stack([0.3 + 0.1 * np.sin(t), 0.5 + 0.1 * t])
    log2 = tmp_path / "log2.csv"
    write_log(log2, Log(t, q2, two.g(q2)))
    args = ["estimate", log2, "--model", "two-link-point-mass", "--method", "adaptive", "--K", "20", "--param", "gamma=5"]
    cli_error(rovo_cli(*args, "-o", tmp_path / "v.csv"), "singular at q0", "a0")
    proc = rovo_cli(*args, "--param", "a0=1,1,1,19.62,9.81", "-o", tmp_path / "v.csv")
    assert proc.returncode == 0, proc.stderr
