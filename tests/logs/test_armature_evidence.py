"""The armature a log asks for: recovered from torque computed with a known motor inertia, none from link-side torque."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from rovo.logs import Log, write_log
from rovo.logs.armature import MOTOR_SIDE_SHARE, armature_evidence

pytest.importorskip("pinocchio")
import rovo.models  # noqa: E402

TRUE = np.array([0.05, 0.02])  # kg m^2, the motors' reflected inertia in the "geared" logs


def motion(rows=3000, dt=0.002, noise=0.0, seed=0):
    """An exciting two-joint motion in closed form: ``(t, q measured, q, v, a)``."""
    t = dt * np.arange(rows)
    w = np.array([[1.3, 2.1], [0.7, 3.3]])
    q = 0.8 * np.sin(t[:, None] * w[0]) + 0.3 * np.sin(t[:, None] * w[1])
    v = 0.8 * w[0] * np.cos(t[:, None] * w[0]) + 0.3 * w[1] * np.cos(t[:, None] * w[1])
    a = -0.8 * w[0] ** 2 * np.sin(t[:, None] * w[0]) - 0.3 * w[1] ** 2 * np.sin(t[:, None] * w[1])
    return t, q + noise * np.random.default_rng(seed).standard_normal(q.shape), q, v, a


@pytest.fixture(scope="module")
def arms():
    return rovo.models.load_urdf("double-pendulum"), rovo.models.load_urdf("double-pendulum", armature=TRUE)


def logs(arms, noise=1e-4):
    """The same motion logged with motor-side torque (the rotors' inertia in it) and with link-side torque."""
    bare, geared = arms
    t, measured, q, v, a = motion(noise=noise)
    return Log(t, measured, geared.inverse_dynamics(q, v, a)), Log(t, measured, bare.inverse_dynamics(q, v, a))


def test_motor_side_torque_gives_the_rotor_inertia_back(arms):
    motor, _ = logs(arms)
    found = armature_evidence(arms[0], motor)
    np.testing.assert_allclose(found.armature, TRUE, rtol=0.03)
    assert found.motor_side.all() and np.all(found.share > 0.8)


def test_link_side_torque_asks_for_none(arms):
    _, link = logs(arms)
    found = armature_evidence(arms[0], link)
    assert not found.motor_side.any() and np.all(found.share < MOTOR_SIDE_SHARE / 4)
    assert np.all(found.armature < 0.05 * TRUE)


def test_a_model_with_the_armature_leaves_nothing_to_fit(arms):
    motor, _ = logs(arms)
    assert not armature_evidence(arms[1], motor).motor_side.any()


def test_a_log_too_short_to_filter_cannot_tell(arms):
    t, q, *_ = motion(rows=40)
    assert armature_evidence(arms[0], Log(t, q, np.zeros_like(q))) is None


def run(tmp_path, log, *extra):
    from rovo.cli import app

    write_log(tmp_path / "log.csv", log)
    args = ["estimate", str(tmp_path / "log.csv"), "--urdf", "double-pendulum", "--method", "observer", "--K", "30",
            "-o", str(tmp_path / "v.csv"), *extra]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    return [line for line in res.stderr.splitlines() if "armature" in line]


def test_the_command_warns_only_where_the_log_is_motor_side(arms, tmp_path):
    motor, link = logs(arms)
    (warning,) = run(tmp_path, motor)
    assert "motor-side" in warning and "joint1" in warning and "joint2" in warning
    suggested = [float(x) for x in warning.split("--armature ")[1].split(" ")[0].split(",")]
    np.testing.assert_allclose(suggested, TRUE, rtol=0.05)
    assert run(tmp_path, link) == []
    assert run(tmp_path, motor, "--armature", "0.05,0.02") == []


def test_a_log_that_cannot_tell_says_once_how_to_silence_it(tmp_path):
    t = 0.002 * np.arange(50)
    (warning,) = run(tmp_path, Log(t, np.zeros((50, 2)), np.zeros((50, 2))))
    assert warning.startswith("warning: no --armature") and "cannot tell" in warning and "silence" in warning
