"""Chapter 5: the 3-DOF PUMA subset, the wall, the force-compensated observer and the force experiment."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import rovo
from rovo.control import ContactForceControl
from rovo.sim.environment import Wall
from rovo.studies.thesis import force
from rovo.models.cartesian import cartesian_dynamics
from rovo.observers import ReducedOrderObserver
from rovo.sim.trajectories import Step, TruncatedEllipse

MODEL = rovo.models.load("puma560-3dof-planar")
P = MODEL.params
vec3 = arrays(np.float64, 3, elements=st.floats(-3.0, 3.0))


def _symbolic():
    """H of 5.4.1 (with I_m2, I_m3 on the diagonal) and its Christoffel C, derived here with sympy."""
    q = sp.symbols("q1:4")
    v = sp.symbols("v1:4")
    c2, c3, c23 = sp.cos(q[1]), sp.cos(q[2]), sp.cos(q[1] + q[2])
    p = {k: sp.nsimplify(getattr(P, k)) for k in ("a1", "a2", "I_z1", "I_z2", "I_z3", "I_m1", "I_m2", "I_m3", "m1", "m2", "m3", "r_x1", "r_y1", "r_x2", "r_x3")}
    a1, a2, m1, m2, m3, rx1, ry1, rx2, rx3 = (p[k] for k in ("a1", "a2", "m1", "m2", "m3", "r_x1", "r_y1", "r_x2", "r_x3"))
    Iz1, Iz2, Iz3, Im1, Im2, Im3 = (p[k] for k in ("I_z1", "I_z2", "I_z3", "I_m1", "I_m2", "I_m3"))
    H11 = Im1 + Iz1 + Iz2 + Iz3 + m1 * (rx1**2 + ry1**2) + m2 * (a1**2 + rx2**2 + 2 * a1 * rx2 * c2) + m3 * (a1**2 + a2**2 + rx3**2 + 2 * a1 * a2 * c2 + 2 * a1 * rx3 * c23 + 2 * a2 * rx3 * c3)
    H12 = Iz2 + Iz3 + m2 * (rx2**2 + a1 * rx2 * c2) + m3 * (a2**2 + rx3**2 + a1 * a2 * c2 + a1 * rx3 * c23 + 2 * a2 * rx3 * c3)
    H13 = Iz3 + m3 * (rx3**2 + a1 * rx3 * c23 + a2 * rx3 * c3)
    H22 = Im2 + Iz2 + Iz3 + m2 * rx2**2 + m3 * (a2**2 + rx3**2 + 2 * a2 * rx3 * c3)
    H23 = Iz3 + m3 * (rx3**2 + a2 * rx3 * c3)
    H33 = Im3 + Iz3 + m3 * rx3**2
    H = sp.Matrix([[H11, H12, H13], [H12, H22, H23], [H13, H23, H33]])
    C = sp.Matrix(3, 3, lambda k, j: sum(sp.Rational(1, 2) * (sp.diff(H[k, j], q[i]) + sp.diff(H[k, i], q[j]) - sp.diff(H[i, j], q[k])) * v[i] for i in range(3)))
    s2, s3, s23 = sp.sin(q[1]), sp.sin(q[2]), sp.sin(q[1] + q[2])
    v1, v2, v3 = v
    printed_C11 = -m2 * a1 * rx2 * v1 * s2 - m3 * (a1 * a2 * v2 * s2 + a1 * rx3 * (v1 + v2) * s23 + a2 * rx3 * v3 * s3)
    printed_rest = {
        (0, 1): -m2 * (a1 * rx2 * (v1 + v2) * s2) - m3 * (a1 * a2 * (v1 + v2) * s2 + a1 * rx3 * (v1 + v2 + v3) * s23 + a2 * rx3 * v3 * s3),
        (0, 2): -m3 * (a1 * rx3 * (v1 + v2 + v3) * s23 + a2 * rx3 * (v1 + v2 + v3) * s3),
        (1, 0): m2 * a1 * rx2 * v1 * s2 + m3 * (a1 * a2 * v1 * s2 + a1 * rx3 * v1 * s23 - a2 * rx3 * v3 * s3),
        (1, 1): -m3 * a2 * rx3 * v3 * s3,
        (1, 2): -m3 * a2 * rx3 * (v1 + v2 + v3) * s3,
        (2, 0): m3 * (a1 * rx3 * v1 * s23 + a2 * rx3 * (v1 + v2) * s3),
        (2, 1): m3 * a2 * rx3 * (v1 + v2) * s3,
        (2, 2): sp.Integer(0),
    }
    f = lambda expr: sp.lambdify((q, v), expr, "numpy")  # noqa: E731
    return f(H), f(C), f(printed_C11), {k: f(e) for k, e in printed_rest.items()}


SYM_H, SYM_C, PRINTED_C11, PRINTED_REST = _symbolic()


@settings(max_examples=40, deadline=None)
@given(vec3, vec3)
def test_H_and_C_equal_the_symbolic_christoffel_derivation(q, v):
    np.testing.assert_allclose(MODEL.H(q), np.array(SYM_H(q, v), dtype=float), atol=1e-12)
    np.testing.assert_allclose(MODEL.C(q, v), np.array(SYM_C(q, v), dtype=float), atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(vec3, vec3)
def test_printed_C_entries_agree_except_the_documented_C11_misprints(q, v):
    C = MODEL.C(q, v)
    for (k, j), entry in PRINTED_REST.items():
        assert C[k, j] == pytest.approx(float(entry(q, v)), abs=1e-12)
    p = P
    corrected = (-(p.m3 * p.a1 * p.a2 + p.m2 * p.a1 * p.r_x2) * v[1] * np.sin(q[1])
                 - p.m3 * p.a1 * p.r_x3 * (v[1] + v[2]) * np.sin(q[1] + q[2]) - p.m3 * p.a2 * p.r_x3 * v[2] * np.sin(q[2]))
    assert C[0, 0] == pytest.approx(corrected, abs=1e-12)


def test_printed_C11_is_wrong():
    q, v = np.array([0.2, 0.9, -0.4]), np.array([1.0, -0.5, 0.7])
    assert abs(float(PRINTED_C11(q, v)) - MODEL.C(q, v)[0, 0]) > 1e-2


@settings(max_examples=40, deadline=None)
@given(vec3, vec3, vec3)
def test_model_properties(q, x, xi):
    H = MODEL.H(q)
    np.testing.assert_allclose(H, H.T, atol=1e-14)
    assert np.linalg.eigvalsh(H).min() > 0
    np.testing.assert_allclose(MODEL.C(q, x) @ xi, MODEL.C(q, xi) @ x, atol=1e-10)  # Property 3
    eps = 1e-6
    Hdot = (MODEL.H(q + eps * x) - MODEL.H(q - eps * x)) / (2 * eps)
    S = Hdot - 2 * MODEL.C(q, x)
    np.testing.assert_allclose(S, -S.T, atol=1e-7)  # Property 4


def _away_from_singularity(q):
    return abs(np.sin(q[1])) > 0.2  # J is singular at q2 = 0, pi


@settings(max_examples=40, deadline=None)
@given(vec3, vec3)
def test_jacobian_and_its_derivative_by_finite_differences(q, v):
    eps = 1e-6
    J_fd = np.column_stack([(MODEL.forward_kinematics(q + eps * e) - MODEL.forward_kinematics(q - eps * e)) / (2 * eps) for e in np.eye(3)])
    np.testing.assert_allclose(MODEL.jacobian(q), J_fd, atol=1e-8)
    Jdot_fd = (MODEL.jacobian(q + eps * v) - MODEL.jacobian(q - eps * v)) / (2 * eps)
    np.testing.assert_allclose(MODEL.jacobian_dot(q, v), Jdot_fd, atol=1e-7)


@settings(max_examples=40, deadline=None)
@given(vec3, vec3)
def test_property_8_cartesian_skew_symmetry(q, v):
    if not _away_from_singularity(q):
        return
    eps = 1e-6
    cd = cartesian_dynamics(MODEL, q, v)
    Hx_dot = (cartesian_dynamics(MODEL, q + eps * v, v).H_x - cartesian_dynamics(MODEL, q - eps * v, v).H_x) / (2 * eps)
    S = Hx_dot - 2 * cd.C_x
    scale = max(1.0, np.abs(Hx_dot).max())
    np.testing.assert_allclose(S / scale, -S.T / scale, atol=1e-6)


def test_cartesian_dynamics_reproduce_joint_dynamics():
    """H_x xdd + C_x xd + F_x xd + g_x = J^-T tau with xd = J qd, xdd = J qdd + Jdot qd."""
    rng = np.random.default_rng(0)
    q, v, a = np.array([0.3, 1.2, -0.5]), rng.normal(size=3), rng.normal(size=3)
    tau = MODEL.inverse_dynamics(q, v, a)
    cd = cartesian_dynamics(MODEL, q, v)
    xd, xdd = cd.J @ v, cd.J @ a + MODEL.jacobian_dot(q, v) @ v
    np.testing.assert_allclose(cd.H_x @ xdd + cd.C_x @ xd + cd.F_x @ xd + cd.g_x, np.linalg.solve(cd.J.T, tau), atol=1e-9)


@pytest.mark.parametrize("elbow", ["up", "down"])
def test_inverse_kinematics_round_trip(elbow):
    pose = np.array([0.5, 0.3, 0.1])
    q = MODEL.inverse_kinematics(pose, elbow=elbow)
    np.testing.assert_allclose(MODEL.forward_kinematics(q), pose, atol=1e-12)
    assert (q[1] > 0) == (elbow == "up")
    with pytest.raises(ValueError, match="out of the arm's reach"):
        MODEL.inverse_kinematics([2.0, 0.0, 0.0])


def test_wall_force_and_truncated_ellipse():
    wall = Wall()
    np.testing.assert_allclose(wall.force([0.65196, 0.2, 0.0]), [19.6, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(wall.force([0.60, 0.2, 0.0]), 0.0)
    traj = TruncatedEllipse()
    np.testing.assert_allclose(traj(0.0).q, [0.3, 0.0, 0.0], atol=1e-12)
    t = np.linspace(0, 10, 20001)
    ref = traj(t)
    assert ref.q[:, 0].max() == pytest.approx(0.65196)
    outside = ~traj.in_wall(t)
    v_fd = np.gradient(ref.q, t, axis=0)
    np.testing.assert_allclose(v_fd[outside][5:-5, 1], ref.v[outside][5:-5, 1], atol=1e-5)
    np.testing.assert_allclose(ref.v[~outside, 0], 0.0)


def test_force_observer_is_the_observer_with_the_contact_torque_removed():
    obs = ReducedOrderObserver(MODEL, [2.0, 2.0, 2.0], "euler")
    state = obs.init(np.array([1.0, 2.0, -2.5]), np.array([0.1, 0.0, -0.1]))
    q, tau, f = np.array([1.001, 2.0, -2.501]), np.array([30.0, 5.0, 1.0]), np.array([19.6, 0.0, 0.0])
    with_force = obs.step(state, q, tau, 0.0025, f_ext=f)[1].v_hat
    by_hand = obs.step(state, q, tau - MODEL.jacobian(state.q_prev).T @ f, 0.0025)[1].v_hat
    np.testing.assert_allclose(with_force, by_hand, atol=1e-14)
    stream = rovo.ReducedOrderObserver(MODEL, K=[2.0, 2.0, 2.0], discretisation="euler").stream(0.0025)
    stream.reset(state.q_prev, v0=state.x_hat)
    np.testing.assert_allclose(stream.update(q, tau, f_ext=f), with_force, atol=1e-12)
    plain = rovo.ReducedOrderObserver(rovo.models.load("puma560-2dof"), K=[2, 2]).stream(0.004)
    plain.reset([0.0, 0.0])
    with pytest.raises(ValueError, match="kinematics"):
        plain.update([0.0, 0.0], [0.0, 0.0], f_ext=[1.0, 0.0])


def _push(substeps: int, compensate: bool = True):
    """Hold a virtual point 1.96 mm inside the wall for 2 s, noise free."""
    q0 = MODEL.inverse_kinematics([0.645, 0.2, 0.0])
    target = Step(np.array([0.65196, 0.2, 0.0]))
    return rovo.simulate(
        MODEL, ContactForceControl(MODEL, [500.0, 500.0, 100.0], [50.0, 50.0, 20.0]),
        ReducedOrderObserver(MODEL, [2.0, 2.0, 2.0], "euler"), target, dt=force.DT, duration=2.0, q0=q0,
        environment=Wall(), substeps=substeps,
    )


def test_halving_the_plant_substep_changes_the_contact_force_by_under_one_percent():
    f8 = _push(force.SUBSTEPS).extras["f_ext"][0, :, 0]
    f16 = _push(2 * force.SUBSTEPS).extras["f_ext"][0, :, 0]
    assert f8[-1] == pytest.approx(19.6, rel=0.05)
    assert np.abs(f8 - f16).max() < 0.01 * 19.6


@pytest.fixture(scope="module")
def experiment():
    """The force experiment on 10 seeds (about a minute), for the two tests marked slow below."""
    return force.run(list(range(10)))


@pytest.mark.slow
def test_observer_force_settles_within_two_seconds_and_stays(experiment):
    settle = np.median(experiment.metrics["observer"]["force_settle_time_s"])
    assert np.isfinite(settle) and settle <= 2.0


@pytest.mark.slow
def test_observer_force_error_at_least_twice_below_hogan_and_less_torque(experiment):
    m = experiment.metrics
    assert np.median(m["hogan"]["force_err_mean_n"]) >= 2 * np.median(m["observer"]["force_err_mean_n"])
    assert np.all(np.median(m["observer"]["torque_mean_nm"], axis=0) < np.median(m["hogan"]["torque_mean_nm"], axis=0))
    assert np.median(m["observer"]["vel_est_rms_mm_s"]) < np.median(m["hogan"]["vel_est_rms_mm_s"])
