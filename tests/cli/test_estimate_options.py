"""``rovo estimate`` reaching the library: --v0, --payload, --locked-joints, every registered method, parameter columns.

The logs are simulated (:func:`rovo.studies.excitation.synthesize_logs`),
so each option is checked against the true velocity or the true parameter
of the run, and the command's output against the library's own estimate.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest
from typer.testing import CliRunner

import rovo
from rovo.cli import app
from rovo.studies.excitation import synthesize_logs
from rovo.logs import Log, read_velocities, write_log
from rovo.observers import REGISTRY, get
from rovo.observers.whole_log import estimate_log, estimate_velocities

runner = CliRunner()
PUMA_URDF = rovo.models.urdf_path("puma560-2dof")
PAYLOAD = 2.0  # kg, the payload the simulated arms carry


def estimate(*args):
    return runner.invoke(app, ["estimate", *map(str, args)])


def columns(path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return {name: np.array([float(r[k]) for r in rows[1:]]) for k, name in enumerate(rows[0])}


def rms(v, truth, start=250):
    return np.sqrt(np.mean((v[start:] - truth[start:]) ** 2, axis=0))


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("estimate-options")


@pytest.fixture(scope="module")
def payload_run(folder):
    """A 6 s log of puma560-2dof-payload carrying a 2 kg payload (a9 = 1.25 + 2 kg), its file and true velocity."""
    model = rovo.models.load("puma560-2dof-payload")
    theta = model.theta.copy()
    theta[8] += PAYLOAD
    (syn,) = synthesize_logs(model, duration=6.0, seed=2, theta=theta)
    path = folder / "payload.csv"
    write_log(path, syn.log)
    return path, syn


# ----------------------------------------------------------------------------- --v0


def test_v0_starts_the_observer_at_the_true_velocity(folder, payload_run):
    path, syn = payload_run
    out = folder / "v0.csv"
    v_start = syn.v[0]
    res = estimate(path, "--model", "puma560-2dof-payload", "--K", 20, "--payload", PAYLOAD,
                   "--v0", ",".join(map(repr, v_start.tolist())), "-o", out)
    assert res.exit_code == 0, res.output
    _, v = read_velocities(out, 2)
    np.testing.assert_array_equal(v[0], v_start)
    res = estimate(path, "--model", "puma560-2dof-payload", "--K", 20, "--payload", PAYLOAD, "-o", out)
    _, v_zero = read_velocities(out, 2)
    # joint 2 starts at 0.28 rad/s: over the first 0.1 s the default start (0) is still decaying, the true one is not
    early = slice(1, 25)
    started, default = (np.mean(np.abs(x[early, 1] - syn.v[early, 1])) for x in (v, v_zero))
    assert started < 0.4 * default, (started, default)


def test_v0_starts_the_filtered_difference_on_its_closed_form(folder, payload_run):
    """(3.11c) is linear: a start v0 adds exactly v0 (1 - K_f dt)^(i-1) to the estimate at sample i >= 1."""
    path, syn = payload_run
    runs = {}
    for v0 in ("0", "0.7,-0.4"):
        out = folder / f"fd-{v0}.csv"
        assert estimate(path, "--model", "puma560-2dof", "--method", "filtered-difference", "--Kf", 30,
                        "--v0", v0, "-o", out).exit_code == 0
        runs[v0] = read_velocities(out, 2)[1]
    i = np.arange(1, len(syn.log.t))[:, None]
    np.testing.assert_allclose(runs["0.7,-0.4"][1:] - runs["0"][1:], [0.7, -0.4] * (1 - 30 * 0.004) ** (i - 1),
                               rtol=0, atol=1e-9)


def test_one_v0_value_is_every_joints(folder, payload_run):
    path, syn = payload_run
    out = folder / "v0-one.csv"
    assert estimate(path, "--model", "puma560-2dof-payload", "--method", "kalman-ca", "--v0", "0.3", "-o", out).exit_code == 0
    model = rovo.models.load("puma560-2dof-payload")
    np.testing.assert_array_equal(read_velocities(out, 2)[1],
                                  estimate_velocities(model, syn.log, "kalman-ca", v0=[0.3, 0.3]))


@pytest.mark.parametrize("args, words", [
    (["--method", "difference", "--v0", "1"], "--v0: method 'difference' takes no initial velocity"),
    (["--method", "savitzky-golay", "--v0", "1"], "--v0: method 'savitzky-golay' takes no initial velocity"),
    (["--K", "20", "--v0", "1,2,3"], "--v0 must have 1 or 2 values"),
    (["--K", "20", "--v0", "fast"], "--v0 must be comma-separated numbers"),
    (["--K", "20", "--v0", "nan,0"], "--v0 must be finite"),
    (["--method", "auto", "--v0", "1"], "--v0 applies to a named --method, not to auto"),
    (["--method", "auto", "--candidates", "difference,,kalman-ca"], "--candidates must be names, comma-separated"),
    (["--method", "auto", "--candidates", "difference,difference"], "--candidates names difference more than once"),
    (["--method", "auto", "--candidates", "difference,nope"], "--candidates: nope is not a registered estimator (registered: observer,"),
    (["--K", "20", "--joints", "j1,,j2"], "--joints must be names, comma-separated"),
    (["--K", "20", "--joints", "j1,j1"], "--joints names j1 more than once"),
])
def test_bad_v0_candidates_or_joints_are_a_one_line_error_and_write_nothing(payload_run, tmp_path, one_line_error, args, words):
    out = tmp_path / "v.csv"
    one_line_error(estimate(payload_run[0], "--model", "puma560-2dof", *args, "-o", out), words)
    assert not out.exists()


def test_the_methods_list_says_which_take_no_v0():
    text = " ".join(estimate("--list-methods").output.split())  # lines may wrap
    for name, spec in REGISTRY.items():
        uses = text.split(f"{name} {spec.summary} (uses ", 1)[1].split(")", 1)[0]
        assert ("takes no --v0" in uses) == (not spec.accepts_v0), uses
        assert ("theta_NAME columns" in uses) == bool(spec.parameter_estimate), uses


# ----------------------------------------------------------------------------- --payload


def test_the_payload_is_what_makes_the_model_the_arm(folder, payload_run):
    """The log's arm carries 2 kg: with --payload 2 the observer's model is exact and its error drops to the noise's."""
    path, syn = payload_run
    out = folder / "payload-v.csv"
    errors = {}
    for given in ([], ["--payload", PAYLOAD]):
        res = estimate(path, "--model", "puma560-2dof-payload", "--K", 20, *given, "-o", out)
        assert res.exit_code == 0, res.output
        errors[bool(given)] = rms(read_velocities(out, 2)[1], syn.v)
    exact = rovo.models.load("puma560-2dof-payload")
    exact = exact.with_theta(syn.theta)
    reference = rms(estimate_velocities(exact, syn.log, "observer", K=20), syn.v)
    np.testing.assert_allclose(errors[True], reference, rtol=1e-9)
    assert np.all(errors[True] < 0.5 * errors[False]), errors


@pytest.fixture(scope="module")
def urdf_payload_run(folder):
    """A 4 s log of the PUMA URDF arm carrying 2 kg at 0.2 m along its forearm."""
    pytest.importorskip("pinocchio")
    arm = rovo.models.from_urdf(PUMA_URDF, armature=[4.71, 0.83])
    (syn,) = synthesize_logs(arm.with_payload(PAYLOAD, (0.2, 0.0, 0.0)), duration=4.0, seed=2)
    path = folder / "urdf-payload.csv"
    write_log(path, syn.log)
    return path, syn


def test_a_urdf_payload_goes_on_the_payload_link_at_its_centre_of_mass(folder, urdf_payload_run):
    path, syn = urdf_payload_run
    out = folder / "urdf-payload-v.csv"
    errors = {}
    for given in (None, f"{PAYLOAD},0,0,0", f"{PAYLOAD},0.2,0,0"):
        res = estimate(path, "--urdf", PUMA_URDF, "--armature", "4.71,0.83", "--K", 20,
                       *(["--payload", given] if given else []), "-o", out)
        assert res.exit_code == 0, res.output
        errors[given] = rms(read_velocities(out, 2)[1], syn.v)
    truth = rms(estimate_velocities(rovo.models.from_urdf(PUMA_URDF, armature=[4.71, 0.83]).with_payload(PAYLOAD, (0.2, 0, 0)),
                                    syn.log, "observer", K=20), syn.v)
    right, at_origin = errors[f"{PAYLOAD},0.2,0,0"], errors[f"{PAYLOAD},0,0,0"]
    np.testing.assert_allclose(right, truth, rtol=1e-9)
    assert np.all(right < 0.5 * errors[None]), errors
    assert right[1] < 0.5 * at_origin[1], errors  # on the elbow's axis the payload barely loads the elbow: CX matters


@pytest.mark.parametrize("args, words", [
    (["--model", "puma560-2dof", "--K", "20", "--payload", "2"], "--payload: model 'puma560-2dof' has no place for a payload"),
    (["--model", "puma560-2dof-payload", "--K", "20", "--payload", "-1"], "--payload: mass must be finite and > 0"),
    (["--model", "puma560-2dof-payload", "--K", "20", "--payload", "0"], "--payload: mass must be finite and > 0"),
    (["--model", "puma560-2dof-payload", "--K", "20", "--payload", "2,0.1"], "--payload must be MASS or MASS,CX,CY,CZ"),
    (["--model", "puma560-2dof-payload", "--K", "20", "--payload", "2,kg"], "--payload must be comma-separated numbers"),
    (["--model", "puma560-2dof-payload", "--K", "20", "--payload", "2,0,0,0.1"], "fixes where its payload sits"),
    (["--model", "puma560-2dof-payload", "--method", "adaptive", "--K", "20", "--param", "gamma=5", "--payload", "2"],
     "--payload sets a9 of 'puma560-2dof-payload', which --method adaptive estimates itself"),
])
def test_a_payload_the_model_cannot_take_is_a_one_line_error(payload_run, tmp_path, one_line_error, args, words):
    out = tmp_path / "v.csv"
    one_line_error(estimate(payload_run[0], *args, "-o", out), words)
    assert not out.exists()


# ----------------------------------------------------------------------------- --locked-joints


@pytest.fixture(scope="module")
def locked_run(folder):
    """The UR5 with its elbow locked (at 0): a 2 s log of the five other joints, and the same log with all six columns."""
    pytest.importorskip("pinocchio")
    from rovo.models import urdf

    try:
        path = urdf.example_robot("ur5")
    except ImportError:
        pytest.skip("example-robot-data is not installed")
    arm = rovo.models.from_urdf(path, locked_joints=["elbow_joint"], damping=5.0, armature=0.5)
    (syn,) = synthesize_logs(arm, duration=2.0, seed=3)
    five, six = folder / "ur5-five.csv", folder / "ur5-six.csv"
    write_log(five, syn.log)
    index = urdf.moving_joint_names(path).index("elbow_joint")
    q, tau = (np.insert(x, index, value, axis=1) for x, value in ((syn.log.q, 0.0), (syn.log.tau, 123.0)))
    write_log(six, Log(syn.log.t, q, tau))
    return path, five, six, syn


def test_a_log_of_every_joint_has_the_locked_ones_dropped(folder, locked_run, one_line_error):
    urdf, five, six, syn = locked_run
    common = ["--urdf", urdf, "--damping", 5, "--armature", 0.5, "--locked-joints", "elbow_joint", "--K", 20]
    outputs = []
    for log in (five, six):
        out = folder / f"v-{log.name}"
        res = estimate(log, *common, "-o", out)
        assert res.exit_code == 0 and "warning" not in res.stderr, res.output
        outputs.append(read_velocities(out, 5)[1])
    np.testing.assert_array_equal(outputs[0], outputs[1])
    crude = rms(estimate_velocities(None, syn.log, "difference"), syn.v, 100)
    assert np.all(rms(outputs[0], syn.v, 100) < 0.2 * crude)  # the five joints' velocities, in their order


def test_a_locked_joint_that_moves_in_the_log_is_warned_about(tmp_path, locked_run):
    urdf, _, six, _ = locked_run
    moved = tmp_path / "moved.csv"
    log = rovo.read_log(six, 6)
    q = log.q.copy()
    q[:, 2] += 0.3
    write_log(moved, Log(log.t, q, log.tau))
    res = estimate(moved, "--urdf", urdf, "--damping", 5, "--armature", 0.5, "--locked-joints", "elbow_joint",
                   "--K", 20, "-o", tmp_path / "v.csv")
    assert res.exit_code == 0, res.output
    assert "warning: --locked-joints: in the log, elbow_joint (column q3) is up to 0.3" in res.stderr


@pytest.mark.parametrize("args, words", [
    (["--locked-joints", "nope"], "--locked-joints: ['nope'] are not moving joints of the URDF (its moving joints: ["),
    (["--locked-joints", "elbow_joint,,wrist_1_joint"], "--locked-joints must be names, comma-separated"),
    (["--locked-joints", "elbow_joint,elbow_joint"], "--locked-joints names elbow_joint more than once"),
    (["--locked-joints", "shoulder_pan_joint,shoulder_lift_joint,elbow_joint,wrist_1_joint,wrist_2_joint,wrist_3_joint"],
     "--locked-joints locks every moving joint"),
    (["--locked-joints", "wrist_1_joint,wrist_2_joint"], "the log has 5 joints (q1..q5), but with --locked-joints the arm has 4"),
])
def test_bad_locked_joints_are_a_one_line_error(locked_run, tmp_path, one_line_error, args, words):
    urdf, five, _, _ = locked_run
    out = tmp_path / "v.csv"
    one_line_error(estimate(five, "--urdf", urdf, "--armature", 0.5, "--K", 20, *args, "-o", out), words)
    assert not out.exists()


@pytest.mark.parametrize("args, words", [
    (["--damping", "1,2"], "--damping must have 5 entries (one per joint), got shape (2,)"),
    (["--armature", "0.1,0.2,0.3"], "--armature must have 5 entries (one per joint), got shape (3,)"),
    (["--armature", "-1"], "--armature must be >= 0 and at most 1e+06 on every joint"),
    (["--damping", "nan"], "--damping must be finite numbers"),
    (["--damping", "1e308"], "--damping must be >= 0 and at most 1e+06 on every joint"),
    (["--damping", "٥"], "--damping must be comma-separated numbers (in ASCII decimal or scientific notation)"),
    (["--armature", "５"], "--armature must be comma-separated numbers (in ASCII decimal or scientific notation)"),
])
def test_bad_damping_or_armature_is_an_error_naming_the_option(locked_run, tmp_path, one_line_error, args, words):
    urdf, five, _, _ = locked_run
    out = tmp_path / "v.csv"
    one_line_error(estimate(five, "--urdf", urdf, "--locked-joints", "elbow_joint", "--K", 20, *args, "-o", out), words)
    assert not out.exists()


@pytest.mark.parametrize("args, words", [
    (["--model", "puma560-2dof"], "--locked-joints applies only with --urdf"),
    (["--model-file", "model.json"], "give no --model, --urdf, --damping, --armature or --locked-joints"),
])
def test_locked_joints_need_a_urdf_arm(payload_run, tmp_path, one_line_error, args, words):
    out = tmp_path / "v.csv"
    one_line_error(estimate(payload_run[0], *args, "--K", 20, "--locked-joints", "elbow", "-o", out), words)


# ----------------------------------------------------------------------------- every method, parameter columns


def typical(name) -> list[str]:
    return [f"--param={p.name}={p.typical!r}" for p in get(name).parameters]


@pytest.mark.parametrize("name", list(REGISTRY))
def test_every_registered_method_runs_from_the_command_line(name, folder, payload_run):
    path, syn = payload_run
    out = folder / f"method-{name}.csv"
    res = estimate(path, "--model", "puma560-2dof-payload", "--method", name, *typical(name), "-o", out)
    assert res.exit_code == 0, res.output
    written = columns(out)
    model = rovo.models.load("puma560-2dof-payload")
    spec = get(name)
    library = estimate_log(model, syn.log, name, **{p.name: p.typical for p in spec.parameters})
    np.testing.assert_array_equal(np.column_stack([written["v1"], written["v2"]]), library.v_hat)
    extra = [c for c in written if c not in ("t", "v1", "v2")]
    assert extra == (["theta_a9"] if spec.parameter_estimate else [])


def test_the_adaptive_observer_writes_its_payload_estimate(folder, payload_run):
    """The theta_a9 column learns the simulated arm's a9 = 1.25 + 2 kg, from 0."""
    path, syn = payload_run
    out = folder / "adaptive.csv"
    res = estimate(path, "--model", "puma560-2dof-payload", "--method", "adaptive", "--K", 20, "--param", "gamma=5", "-o", out)
    assert res.exit_code == 0 and "theta_a9" in res.output, res.output
    a9 = columns(out)["theta_a9"]
    assert a9[0] == 0.0 and abs(np.mean(a9[-500:]) - syn.theta[8]) < 0.3


def test_the_adaptive_observer_on_a_urdf_arm_writes_the_payload_parameters(folder, urdf_payload_run):
    path, syn = urdf_payload_run
    arm = rovo.models.from_urdf(PUMA_URDF, armature=[4.71, 0.83])
    out = folder / "adaptive-urdf.csv"
    res = estimate(path, "--urdf", PUMA_URDF, "--armature", "4.71,0.83", "--method", "adaptive", "--K", 20,
                   "--param", "gamma=2,0.5,0.5,0.5,0.05,0.05,0.05,0.05,0.05,0.05", "-o", out)
    assert res.exit_code == 0, res.output
    written = columns(out)
    assert list(written)[3:] == [f"theta_{name}" for name in arm.unknown]
    assert arm.unknown == tuple(f"payload.{p}" for p in rovo.models.urdf.INERTIAL_NAMES)
    gamma = [2, 0.5, 0.5, 0.5, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]
    library = estimate_log(arm, syn.log, "adaptive", K=20, gamma=gamma).extras["a_hat"]
    np.testing.assert_array_equal(np.column_stack([written[f"theta_{name}"] for name in arm.unknown]), library)
    assert np.ptp(written["theta_payload.m"]) > 0.1  # it adapts (ten parameters are not all excited by a planar motion)


def test_a_required_parameter_without_an_alias_is_named_as_param(payload_run, tmp_path, one_line_error):
    one_line_error(estimate(payload_run[0], "--model", "puma560-2dof-payload", "--method", "adaptive", "--K", 20,
                            "-o", tmp_path / "v.csv"),
                   "--method adaptive needs --param gamma (adaptation gain, one or one per unknown parameter)")
