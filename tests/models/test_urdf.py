"""URDF models through Pinocchio: the model contract, the analytic PUMA, kinematics, stiff arms, payloads.

The property tests are those of ``test_models.py`` (SPEC 1) on URDF arms; the
PUMA 2-DOF URDF shipped with rovo (``rovo.models.urdf_path("puma560-2dof")``) is compared with the analytic model of
3.5.1; J and J-dot with finite differences of the forward kinematics.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pin = pytest.importorskip("pinocchio")

import rovo  # noqa: E402
from rovo.models.urdf import example_robot, from_urdf, payload_parameters  # noqa: E402
from rovo.observers import ReducedOrderObserver  # noqa: E402
from rovo.models.base import ArmModel  # noqa: E402
from rovo.observers.reduced_order import STIFF_THRESHOLD, stiffness  # noqa: E402
from support.dynamics import states, torque  # noqa: E402

PUMA_URDF = rovo.models.urdf_path("puma560-2dof")
SETTINGS = settings(max_examples=20, deadline=None)

try:
    example_robot("ur5")
    HAVE_ERD = True
except ImportError:
    HAVE_ERD = False
needs_erd = pytest.mark.skipif(not HAVE_ERD, reason="example-robot-data is not installed")


def _models():
    out = {"puma-urdf": from_urdf(PUMA_URDF, armature=[4.71, 0.83])}
    if HAVE_ERD:
        out["ur5"] = from_urdf(example_robot("ur5"), damping=2.0, armature=0.05)
        out["panda"] = from_urdf(example_robot("panda"))
        out["kinova"] = from_urdf(example_robot("kinova"))  # continuous joints
    return out


MODELS = _models()
KEYS = list(MODELS)


def _given_states(test):
    @pytest.mark.parametrize("key", KEYS)
    @SETTINGS
    @given(data=st.data())
    def wrapper(key, data):
        model = MODELS[key]
        q, v, xi, a = data.draw(states(model.n_dof))
        test(model, q, v, xi, a)

    wrapper.__name__ = test.__name__
    return wrapper


# ----------------------------------------------------------------------------- the contract (SPEC 1)


@_given_states
def test_H_symmetric_positive_definite(model, q, v, xi, a):
    H = model.H(q)
    np.testing.assert_allclose(H, H.T, rtol=0, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(H) > 0)


@_given_states
def test_property3_christoffel_symmetry(model, q, v, xi, a):
    np.testing.assert_allclose(model.C(q, v) @ xi, model.C(q, xi) @ v, rtol=1e-10, atol=1e-10)


@_given_states
def test_property4_Hdot_minus_2C_skew(model, q, v, xi, a):
    eps = 1e-6
    Hdot = (model.H(q + eps * v) - model.H(q - eps * v)) / (2 * eps)
    N = Hdot - 2 * model.C(q, v)
    np.testing.assert_allclose(N + N.T, 0.0, atol=1e-6)


@_given_states
def test_regressor_identity_2_14b(model, q, v, xi, a):
    Y = model.regressor(q, v, a, xi)
    assert Y.shape == (model.n_dof, 13 * model.n_dof + 10)
    np.testing.assert_allclose(Y @ model.theta, torque(model, q, v, a, xi), rtol=1e-10, atol=1e-9)


@_given_states
def test_regressor_identity_2_14a(model, q, v, xi, a):
    Y = model.regressor(q, v, a)
    np.testing.assert_allclose(Y @ model.theta, model.inverse_dynamics(q, v, a), rtol=1e-10, atol=1e-9)


@_given_states
def test_split_regressor_payload_columns(model, q, v, xi, a):
    Y_k, Y_u = model.split_regressor(q, v, a, xi)
    assert Y_u.shape == (model.n_dof, 10)
    p = model.parameterisation
    np.testing.assert_allclose(Y_k @ model.theta[p.known_index] + Y_u @ model.theta[p.unknown_index],
                               torque(model, q, v, a, xi), rtol=1e-10, atol=1e-9)


@_given_states
def test_fdyn_inverts_inverse_dynamics(model, q, v, xi, a):
    np.testing.assert_allclose(model.fdyn(q, v, model.inverse_dynamics(q, v, a)), a, rtol=1e-8, atol=1e-8)


@_given_states
def test_fdyn_point_equals_fdyn(model, q, v, xi, a):
    tau = 5.0 * xi
    point = model.fdyn_point(q.tolist(), v.tolist(), tau.tolist())
    assert isinstance(point, list) and len(point) == model.n_dof
    np.testing.assert_allclose(point, model.fdyn(q, v, tau), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("key", KEYS)
def test_batched_inputs_equal_loop(key):
    model = MODELS[key]
    n, rng = model.n_dof, np.random.default_rng(3)
    q, v, a = (rng.uniform(-2, 2, (2, 3, n)) for _ in range(3))
    batched = {"H": model.H(q), "C": model.C(q, v), "g": model.g(q), "fdyn": model.fdyn(q, v, a), "Y": model.regressor(q, v, a)}
    assert batched["H"].shape == (2, 3, n, n) and batched["Y"].shape == (2, 3, n, 13 * n + 10)
    for idx in np.ndindex(2, 3):
        single = {"H": model.H(q[idx]), "C": model.C(q[idx], v[idx]), "g": model.g(q[idx]),
                  "fdyn": model.fdyn(q[idx], v[idx], a[idx]), "Y": model.regressor(q[idx], v[idx], a[idx])}
        for k in batched:
            np.testing.assert_allclose(batched[k][idx], single[k], rtol=1e-13, atol=1e-12, err_msg=k)


def test_batched_theta_equals_loop():
    model = MODELS["puma-urdf"]
    rng = np.random.default_rng(4)
    thetas = model.theta * rng.uniform(0.9, 1.1, (3, len(model.theta)))
    q, v, tau = (rng.uniform(-2, 2, (3, 2)) for _ in range(3))
    batched = model.with_theta(thetas)
    for b in range(3):
        one = model.with_theta(thetas[b])
        np.testing.assert_allclose(batched.fdyn(q, v, tau)[b], one.fdyn(q[b], v[b], tau[b]), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(batched.H(q)[b], one.H(q[b]), rtol=1e-13, atol=1e-13)


def test_coulomb_friction_smoothed_and_in_the_regressor():
    model = from_urdf(PUMA_URDF, coulomb=[3.0, 1.0], coulomb_velocity=0.05)
    rng = np.random.default_rng(5)
    q, v, a, xi = (rng.uniform(-1, 1, 2) for _ in range(4))
    expected = model.H(q) @ a + model.C(q, v) @ xi + model.F @ xi + np.array([3.0, 1.0]) * np.tanh(xi / 0.05) + model.g(q)
    np.testing.assert_allclose(model.regressor(q, v, a, xi) @ model.theta, expected, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(model.fdyn(q, v, model.inverse_dynamics(q, v, a)), a, rtol=1e-9, atol=1e-9)
    slope = model.friction_slope(np.zeros(2))
    np.testing.assert_allclose(slope, model.damping + np.array([3.0, 1.0]) / 0.05)


# ----------------------------------------------------------------------------- PUMA: URDF vs analytic (3.5.1)


@SETTINGS
@given(q=st.lists(st.floats(-math.pi, math.pi), min_size=2, max_size=2), v=st.lists(st.floats(-3, 3), min_size=2, max_size=2))
def test_puma_urdf_agrees_with_the_analytic_model(q, v):
    urdf, analytic = MODELS["puma-urdf"], rovo.models.load("puma560-2dof")
    q, v = np.array(q), np.array(v)
    np.testing.assert_allclose(urdf.H(q), analytic.H(q), rtol=0, atol=1e-9)
    np.testing.assert_allclose(urdf.C(q, v), analytic.C(q, v), rtol=0, atol=1e-9)
    np.testing.assert_allclose(urdf.g(q), analytic.g(q), rtol=0, atol=1e-9)
    np.testing.assert_allclose(urdf.fdyn(q, v, 10 * v), analytic.fdyn(q, v, 10 * v), rtol=0, atol=1e-9)


def test_puma_urdf_friction_limits_and_load():
    urdf = rovo.models.load(str(PUMA_URDF))
    np.testing.assert_array_equal(urdf.F, np.diag([27.6, 4.54]))
    np.testing.assert_array_equal(urdf.tau_max, [156.0, 63.3])
    assert urdf.joint_names == ("shoulder", "elbow") and urdf.payload_link == "forearm"
    np.testing.assert_allclose(urdf.q_max, [3.14159, 3.14159])


# ----------------------------------------------------------------------------- kinematics


@pytest.mark.parametrize("key", [k for k in KEYS if k != "puma-urdf"] + ["puma-urdf"])
def test_jacobian_and_jdot_against_finite_differences(key):
    model = MODELS[key]
    frame = "wrist" if key == "puma-urdf" else None
    rng = np.random.default_rng(6)
    q, v = rng.uniform(-1.5, 1.5, model.n_dof), rng.uniform(-1, 1, model.n_dof)
    J = model.jacobian(q, frame)
    eps = 1e-6
    for j in range(model.n_dof):
        dq = np.zeros(model.n_dof)
        dq[j] = eps
        T1, T0 = model.frame_placement(q + dq, frame), model.frame_placement(q - dq, frame)
        np.testing.assert_allclose((T1[:3, 3] - T0[:3, 3]) / (2 * eps), J[:3, j], atol=1e-7)
        dR = (T1[:3, :3] - T0[:3, :3]) / (2 * eps) @ model.frame_placement(q, frame)[:3, :3].T
        np.testing.assert_allclose([dR[2, 1], dR[0, 2], dR[1, 0]], J[3:, j], atol=1e-7)
    Jdot_fd = (model.jacobian(q + eps * v, frame) - model.jacobian(q - eps * v, frame)) / (2 * eps)
    np.testing.assert_allclose(model.jacobian_dot(q, v, frame), Jdot_fd, atol=1e-6)


# ----------------------------------------------------------------------------- payload


@needs_erd
def test_payload_parameters_reproduce_a_payload_link():
    nominal = MODELS["ur5"]
    mass, com, inertia = 1.7, (0.02, -0.01, 0.06), np.diag([0.003, 0.004, 0.002])
    loaded = nominal.with_payload(mass, com, inertia)
    estimated = nominal.with_theta(nominal.parameterisation.with_unknown(payload_parameters(mass, com, inertia)))
    rng = np.random.default_rng(7)
    q, v = rng.uniform(-2, 2, (4, 6)), rng.uniform(-1, 1, (4, 6))
    np.testing.assert_allclose(estimated.H(q), loaded.H(q), atol=1e-10)
    np.testing.assert_allclose(estimated.bias(q, v), loaded.bias(q, v), atol=1e-9)


@needs_erd
def test_streaming_adaptive_observer_on_a_urdf_arm_equals_functional_form():
    """The UR5's one-sample adaptive path (Pinocchio on floats) is the functional step.

    Both laws with a box; without one, where updates are rejected; payloads away from the joint's frame and mid-chain.
    """
    from support.adaptive import moving_log, stream_against_functional

    ur5 = from_urdf(example_robot("ur5"))
    q, tau = moving_log(ur5, 300, 0.002, 1e-3)
    dts = np.full(300, 0.002)
    gamma = np.array([2.0, 0.5, 0.5, 0.5] + [0.05] * 6)
    lo = np.array([0.0, -0.5, -0.5, -0.5] + [-0.2] * 6)
    for law in ("decorrelated", "euler"):
        stream_against_functional(ur5, 10.0, gamma, q, tau, dts, bounds=(lo, -lo + np.r_[5.0, [0.0] * 9]), law=law)
    assert stream_against_functional(ur5, 10.0, gamma, q, tau, dts) > 0
    # a payload on a frame away from its joint's origin (the change of frame T is not the identity), and mid-chain
    for link in ("tool0", "forearm_link"):
        stream_against_functional(from_urdf(example_robot("ur5"), payload_link=link), 10.0, 0.2 * gamma, q, tau, dts,
                                  bounds=(lo, -lo + np.r_[5.0, [0.0] * 9]))


@needs_erd
@pytest.mark.parametrize("coulomb", [False, True])
def test_streaming_adaptive_observer_on_a_stiff_urdf_arm_equals_functional_form(coulomb):
    """A damped UR5 at 500 Hz is stiff ("auto" resolves to semi-implicit): its float path, with the damped solve
    of the estimated model on Pinocchio, is the functional step, with linear friction and with a Coulomb term whose
    slope moves with the estimate."""
    from support.adaptive import moving_log, stream_against_functional

    ur5 = from_urdf(example_robot("ur5"), damping=20.0, armature=0.05, coulomb=np.full(6, 2.0) if coulomb else False)
    assert rovo.AdaptiveObserver(ur5, 10.0, 0.1).stream(0.002).estimator.resolved(0.002) == "semi-implicit"
    q, tau = moving_log(ur5, 300, 0.002, 1e-3)
    gamma = np.array([2.0, 0.5, 0.5, 0.5] + [0.05] * 6)
    lo = np.array([0.0, -0.5, -0.5, -0.5] + [-0.2] * 6)
    stream_against_functional(ur5, 10.0, gamma, q, tau, np.full(300, 0.002), bounds=(lo, -lo + np.r_[5.0, [0.0] * 9]))


@pytest.mark.slow
@needs_erd
def test_adaptive_observer_controller_estimates_an_unknown_payload():
    """4.2-4.12 on a URDF arm: the payload mass is estimated through the regressor while tracking."""
    from rovo.control import AdaptiveTracking, ModelBasedTracking
    from rovo.studies.urdf_validation import quintic
    from rovo.observers import AdaptiveObserver

    model = from_urdf(example_robot("ur5"), damping=20.0)
    true = model.with_payload(2.0, com=(0.0, 0.0, 0.05))
    q0 = np.array([0.0, -1.2, 1.5, -1.8, -1.57, 0.0])
    traj = quintic(q0, np.full(6, np.deg2rad(30)), 2.0)
    h, w = np.diag(model.H(q0)), 20.0
    Kp, Kd = w * (w * h + model.damping), 2 * w * h
    lo = np.array([0, -0.5, -0.5, -0.5] + [-0.2] * 6)
    gamma = np.array([2.0, 0.5, 0.5, 0.5] + [0.05] * 6)
    common = dict(dt=0.002, duration=4.0, q0=q0, sensor=rovo.PositionSensor(np.deg2rad(0.0818)), plant=rovo.RK4Plant(true))
    est = AdaptiveObserver(model, 10.0, gamma, law="decorrelated", bounds=(lo, -lo + np.r_[5.0, [0] * 9]), reference=traj)
    adaptive = rovo.simulate(model, AdaptiveTracking(model, Kp, Kd), est, traj, **common)
    fixed = rovo.simulate(model, ModelBasedTracking(model, Kp, Kd), ReducedOrderObserver(model, 10.0), traj, **common)
    mass = adaptive.extras["a_hat"][0, :, 0]
    assert abs(np.mean(mass[-250:]) - 2.0) < 0.4
    err = lambda tr: rovo.sim.metrics.trace_metrics(tr)["pos_err_mean_deg"][0]  # noqa: E731
    assert np.mean(err(adaptive)) < 0.5 * np.mean(err(fixed))


# ----------------------------------------------------------------------------- stiff arms


def _log_of(model, dt, q0, amplitude_deg=15.0, duration=2.5, sigma_deg=0.0818):
    """A closed-loop run of ``model`` on its own RK4 plant (computed torque on a filtered difference)."""
    from rovo.control import ComputedTorque
    from rovo.studies.urdf_validation import quintic
    from rovo.observers import FilteredDifference

    traj = quintic(q0, np.full(model.n_dof, np.deg2rad(amplitude_deg)), 1.0)
    return rovo.simulate(model, ComputedTorque(model, 100.0, 20.0), FilteredDifference(model, 20.0), traj, dt=dt,
                         duration=duration, q0=q0, sensor=rovo.PositionSensor(np.deg2rad(sigma_deg)))


def _stream(model, trace, disc):
    """The streaming estimate over the trace; rows after a divergence (FloatingPointError) are inf."""
    obs = ReducedOrderObserver(model, 10.0, discretisation=disc, allow_stiff=True).stream(trace.dt)
    out = np.full((len(trace.t), model.n_dof), np.inf)
    out[0] = obs.reset(trace.q_meas[0, 0])
    try:
        for i in range(1, len(trace.t)):
            out[i] = obs.update(trace.q_meas[0, i], trace.tau[0, i - 1])
    except FloatingPointError:
        pass
    return out


STIFF = [("ur5", 0.002, (0.0, -1.2, 1.5, -1.8, -1.57, 0.0)), ("panda", 0.001, (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785))]


@pytest.mark.slow
@needs_erd
@pytest.mark.parametrize("name,dt,q0", STIFF, ids=[s[0] for s in STIFF])
def test_explicit_updates_diverge_on_a_damped_arm_and_semi_implicit_does_not(name, dt, q0):
    model = from_urdf(example_robot(name), damping=20.0)
    assert stiffness(model, dt) > 2.0  # beyond the explicit update's limit
    trace = _log_of(model, dt, np.array(q0))
    rms = {}
    for disc in ("euler", "zoh", "semi-implicit", "auto"):
        v = _stream(model, trace, disc)
        err = v[int(0.5 / dt):] - trace.v[0, int(0.5 / dt):]
        rms[disc] = np.sqrt(np.mean(err**2, axis=0)) if np.all(np.isfinite(err)) else np.full(model.n_dof, np.inf)
    assert np.all(~np.isfinite(rms["euler"]) | (rms["euler"] > 1.0))
    assert np.all(~np.isfinite(rms["zoh"]) | (rms["zoh"] > 1.0))
    # stable and accurate: the noise floor K sigma is 0.014 rad/s
    assert np.all(rms["semi-implicit"] < 0.025), rms["semi-implicit"]
    np.testing.assert_array_equal(rms["auto"], rms["semi-implicit"])
    for disc in ("euler", "zoh"):  # refused without the override, naming the number and the rule that works
        with pytest.raises(ValueError, match=r"diverges on this arm.*= \d.*'semi-implicit'"):
            ReducedOrderObserver(model, 10.0, discretisation=disc).stream(dt)


def test_auto_is_zoh_on_the_thesis_arms_and_on_undamped_urdfs():
    puma = rovo.models.load("puma560-2dof")
    assert stiffness(puma, 0.004) < STIFF_THRESHOLD
    assert ReducedOrderObserver(puma, [20, 20]).stream(0.004).discretisation == "zoh"
    if HAVE_ERD:
        assert ReducedOrderObserver(from_urdf(example_robot("ur5")), 10.0).stream(0.002).discretisation == "zoh"
        assert ReducedOrderObserver(from_urdf(example_robot("ur5"), damping=20.0), 10.0).stream(0.002).discretisation == "semi-implicit"


def test_semi_implicit_equals_zoh_without_friction_and_streaming_equals_functional():
    model = from_urdf(PUMA_URDF, damping=0.0, armature=[4.71, 0.83])
    rng = np.random.default_rng(8)
    q_prev, x, tau, q = rng.uniform(-1, 1, (4, 2))
    si = ReducedOrderObserver(model, [20.0, 5.0], "semi-implicit").step(ReducedOrderObserver(model, [20.0, 5.0]).init(q_prev, x), q, tau, 0.004)[1].v_hat
    zoh = ReducedOrderObserver(model, [20.0, 5.0], "zoh").step(ReducedOrderObserver(model, [20.0, 5.0]).init(q_prev, x), q, tau, 0.004)[1].v_hat
    np.testing.assert_allclose(si, zoh, rtol=1e-12, atol=1e-12)
    damped = MODELS["puma-urdf"]
    trace = _log_of(damped, 0.004, np.array([0.3, 0.5]), duration=1.0)
    func = ReducedOrderObserver(damped, [20.0, 5.0], "semi-implicit")
    obs = ReducedOrderObserver(damped, [20.0, 5.0], discretisation="semi-implicit").stream(0.004)
    state, _ = func.init(trace.q_meas[:, 0]), obs.reset(trace.q_meas[0, 0])
    for i in range(1, len(trace.t)):
        state, (x_f,) = func.step(state, trace.q_meas[:, i], trace.tau[:, i - 1], 0.004)
        np.testing.assert_allclose(obs.update(trace.q_meas[0, i], trace.tau[0, i - 1]), x_f[0], rtol=1e-10, atol=1e-10)


def test_fdyn_damped_is_the_solve_with_added_inertia():
    model = MODELS["puma-urdf"]
    rng = np.random.default_rng(9)
    q, v, tau, e = rng.uniform(-1, 1, (4, 2))
    e = np.abs(e)
    dense = np.linalg.solve(model.H(q) + np.diag(e), tau - model.bias(q, v))
    np.testing.assert_allclose(model.fdyn_damped(q, v, tau, e), dense, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ArmModel.fdyn_damped(model, q, v, tau, e), dense, rtol=1e-12, atol=1e-12)  # the default
    np.testing.assert_allclose(model.fdyn_damped_point(q.tolist(), v.tolist(), tau.tolist(), e.tolist()), dense, rtol=1e-12)


# ----------------------------------------------------------------------------- joints and errors


@needs_erd
def test_mimic_fingers_locked_continuous_joints_unbounded():
    panda = MODELS["panda"]
    assert panda.n_dof == 7 and set(panda.locked_joints) == {"panda_finger_joint1", "panda_finger_joint2"}
    np.testing.assert_allclose(panda.q_min[3], -3.0718)
    kinova = MODELS["kinova"]
    assert kinova.n_dof == 6 and np.isinf(kinova.q_max[0])
    locked = from_urdf(example_robot("ur5"), locked_joints=["wrist_3_joint"])
    assert locked.n_dof == 5 and "wrist_3_joint" not in locked.joint_names


@needs_erd
def test_locking_at_a_non_zero_position_keeps_the_kinematics():
    """A joint whose range excludes 0 is locked mid-range; the fixed origin must carry that rotation."""
    panda = MODELS["panda"]
    locked = from_urdf(example_robot("panda"), locked_joints=["panda_joint4"], frame="panda_link7")
    q = np.array([0.1, -0.5, 0.2, 0.3, 1.2, -0.4])
    full = np.insert(q, 3, locked.locked_joints["panda_joint4"])
    np.testing.assert_allclose(locked.frame_placement(q), panda.frame_placement(full, "panda_link7"), atol=1e-12)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"path": "/no/such/arm.urdf"}, "path"),
        ({"damping": [1.0, 2.0, 3.0]}, "damping"),
        ({"armature": [-1.0, 0.0]}, "armature"),
        ({"payload_link": "nope"}, "payload_link"),
        ({"payload_link": "base"}, "payload_link"),
        ({"frame": "nope"}, "frame"),
        ({"locked_joints": ["nope"]}, "locked_joints"),
        ({"coulomb_velocity": 0.0}, "coulomb_velocity"),
    ],
)
def test_bad_input_names_the_argument(kwargs, match):
    kwargs = {"path": PUMA_URDF, **kwargs}
    with pytest.raises(ValueError, match=match):
        from_urdf(**kwargs)


def test_invalid_files_and_unknown_frames(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link name='a'>")
    with pytest.raises(ValueError, match="path"):
        from_urdf(bad)
    floating = tmp_path / "floating.urdf"
    floating.write_text("<robot name='f'><link name='a'/><link name='b'/><joint name='j' type='floating'>"
                        "<parent link='a'/><child link='b'/></joint></robot>")
    with pytest.raises(ValueError, match="floating"):
        from_urdf(floating)
    with pytest.raises(ValueError, match="frame"):
        MODELS["puma-urdf"].jacobian([0.0, 0.0], "nope")
    with pytest.raises(ValueError, match="model must be one of"):
        rovo.models.load("no-such-model")


@pytest.mark.parametrize("key", KEYS)
def test_with_theta_keeps_the_limits_and_the_reference(key):
    model = MODELS[key]
    other = model.with_theta(model.theta)
    for name in ("q_min", "q_max", "q_reference", "tau_max"):
        np.testing.assert_array_equal(getattr(other, name), getattr(model, name), err_msg=name)
    assert other.has_regressor and other.damping_rate == model.damping_rate
