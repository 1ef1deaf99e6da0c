"""Model properties (SPEC 1): structure, Properties 3-5, forward dynamics, thesis closed forms.

Every reference value is written out independently here, from SPEC 1.1-1.3 and
thesis 2.2 / 3.5.1, rather than computed through the library.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rovo
from rovo.models import ServoParams, TwoLinkPointMassParams, two_link_point_mass
from rovo.models import componentwise
from rovo.models.base import ArmModel
from support.dynamics import states, torque, vec

PI = math.pi
GRAVITY = 9.81


def _model(key):
    if key == "two-link-point-mass/masses":
        return two_link_point_mass(parameterisation="masses")
    return rovo.models.load(key)


MODEL_KEYS = ["puma560-2dof", "two-link-point-mass", "servo", "two-link-point-mass/masses"]
PLANAR_KEYS = ["puma560-2dof", "two-link-point-mass", "two-link-point-mass/masses"]
MODELS = {k: _model(k) for k in MODEL_KEYS}

SETTINGS = settings(max_examples=50, deadline=None)


def _given_states(test):
    """Run ``test(key, model, q, v, xi, a)`` for each model over random states."""

    @pytest.mark.parametrize("key", MODEL_KEYS)
    @SETTINGS
    @given(data=st.data())
    def wrapper(key, data):
        model = MODELS[key]
        q, v, xi, a = data.draw(states(model.n_dof))
        test(key, model, q, v, xi, a)

    wrapper.__name__ = test.__name__
    wrapper.__doc__ = test.__doc__
    return wrapper


# ----------------------------------------------------------------------------- structure


@_given_states
def test_H_symmetric_positive_definite(key, model, q, v, xi, a):
    H = model.H(q)
    assert H.shape == (model.n_dof, model.n_dof)
    np.testing.assert_allclose(H, H.T, rtol=0, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(H) > 0)


@_given_states
def test_property3_C_x_xi_equals_C_xi_x(key, model, q, v, xi, a):
    lhs = model.C(q, v) @ xi
    rhs = model.C(q, xi) @ v
    np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-12)


@_given_states
def test_property4_Hdot_minus_2C_skew(key, model, q, v, xi, a):
    eps = 1e-6
    Hdot = (model.H(q + eps * v) - model.H(q - eps * v)) / (2 * eps)
    N = Hdot - 2 * model.C(q, v)
    np.testing.assert_allclose(N + N.T, 0.0, atol=1e-6)
    # the check is not vacuous: Hdot itself is non-zero for a moving planar arm
    if key != "servo" and abs(v[1]) > 0.5 and abs(math.sin(q[1])) > 0.3:
        assert np.max(np.abs(Hdot)) > 1e-3


@_given_states
def test_regressor_identity_2_14b(key, model, q, v, xi, a):
    Y = model.regressor(q, v, a, xi)
    assert Y.shape == (model.n_dof, len(model.theta))
    np.testing.assert_allclose(Y @ model.theta, torque(model, q, v, a, xi), rtol=1e-12, atol=1e-10)


@_given_states
def test_regressor_identity_2_14a(key, model, q, v, xi, a):
    Y = model.regressor(q, v, a)
    np.testing.assert_allclose(Y @ model.theta, torque(model, q, v, a, v), rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(Y @ model.theta, model.inverse_dynamics(q, v, a), rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("key", PLANAR_KEYS)
@SETTINGS
@given(data=st.data())
def test_split_regressor_reproduces_dynamics(key, data):
    model = MODELS[key]
    q, v, xi, a = data.draw(states(2))
    p = model.parameterisation
    Y_k, Y_u = model.split_regressor(q, v, a, xi)
    assert Y_k.shape == (2, len(p.known_index)) and Y_u.shape == (2, len(p.unknown_index))
    assert len(p.unknown_index) > 0
    tau = Y_k @ model.theta[p.known_index] + Y_u @ model.theta[p.unknown_index]
    np.testing.assert_allclose(tau, torque(model, q, v, a, xi), rtol=1e-12, atol=1e-10)


@_given_states
def test_fdyn_inverts_inverse_dynamics(key, model, q, v, xi, a):
    tau = model.inverse_dynamics(q, v, a)
    np.testing.assert_allclose(model.fdyn(q, v, tau), a, rtol=1e-9, atol=1e-9)
    # and the other way round, from a torque
    acc = model.fdyn(q, v, xi * 10.0)
    np.testing.assert_allclose(model.inverse_dynamics(q, v, acc), xi * 10.0, rtol=1e-9, atol=1e-9)


@_given_states
def test_fdyn_point_equals_fdyn(key, model, q, v, xi, a):
    tau = 20.0 * xi
    point = model.fdyn_point(q.tolist(), v.tolist(), tau.tolist())
    assert isinstance(point, list) and len(point) == model.n_dof
    np.testing.assert_allclose(point, model.fdyn(q, v, tau), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("key", MODEL_KEYS)
@pytest.mark.parametrize("batch", [(5,), (3, 4)])
def test_batched_inputs_equal_loop(key, batch):
    model = MODELS[key]
    n = model.n_dof
    rng = np.random.default_rng(42)
    q = rng.uniform(-PI, PI, batch + (n,))
    v = rng.uniform(-3, 3, batch + (n,))
    xi = rng.uniform(-3, 3, batch + (n,))
    a = rng.uniform(-10, 10, batch + (n,))
    tau = rng.uniform(-50, 50, batch + (n,))
    out = {
        "H": model.H(q),
        "C": model.C(q, v),
        "g": model.g(q),
        "fdyn": model.fdyn(q, v, tau),
        "id": model.inverse_dynamics(q, v, a),
        "Y": model.regressor(q, v, a, xi),
    }
    assert out["H"].shape == batch + (n, n)
    assert out["C"].shape == batch + (n, n)
    assert out["fdyn"].shape == batch + (n,)
    assert out["Y"].shape == batch + (n, len(model.theta))
    for idx in np.ndindex(*batch):
        single = {
            "H": model.H(q[idx]),
            "C": model.C(q[idx], v[idx]),
            "g": model.g(q[idx]),
            "fdyn": model.fdyn(q[idx], v[idx], tau[idx]),
            "id": model.inverse_dynamics(q[idx], v[idx], a[idx]),
            "Y": model.regressor(q[idx], v[idx], a[idx], xi[idx]),
        }
        for k in out:
            np.testing.assert_allclose(out[k][idx], single[k], rtol=1e-13, atol=1e-13, err_msg=k)


# ----------------------------------------------------------------------------- PUMA 560 (SPEC 1.3)


@SETTINGS
@given(q=vec(2, -PI, PI), v=vec(2, -3, 3))
def test_puma_closed_forms(q, v):
    h0, h1, h2, g1, g2, im1, im2, f1, f2 = 2.08, 0.373, 0.336, 37.2, 8.47, 4.71, 0.83, 27.6, 4.54
    model = rovo.models.load("puma560-2dof")
    c1, c2, s2, c12 = math.cos(q[0]), math.cos(q[1]), math.sin(q[1]), math.cos(q[0] + q[1])
    H = np.array([[im1 + h0 + 2 * h1 * c2, h2 + h1 * c2], [h2 + h1 * c2, im2 + h2]])
    C = h1 * s2 * np.array([[-v[1], -(v[0] + v[1])], [v[0], 0.0]])
    g = np.array([g1 * c1 + g2 * c12, g2 * c12])
    np.testing.assert_allclose(model.H(q), H, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(model.C(q, v), C, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(model.g(q), g, rtol=1e-14, atol=1e-13)
    np.testing.assert_allclose(model.F, np.diag([f1, f2]), rtol=0, atol=0)


def test_puma_torque_limits():
    np.testing.assert_array_equal(rovo.models.load("puma560-2dof").tau_max, [156.0, 63.3])


# ----------------------------------------------------------------------------- two-link point mass (2.2)


def _point_mass_H_g(q, m1, m2, l1, l2, gr):
    c1, c2, c12 = math.cos(q[0]), math.cos(q[1]), math.cos(q[0] + q[1])
    H = np.array(
        [
            [m1 * l1**2 + m2 * (l1**2 + l2**2 + 2 * l1 * l2 * c2), m2 * (l2**2 + l1 * l2 * c2)],
            [m2 * (l2**2 + l1 * l2 * c2), m2 * l2**2],
        ]
    )
    g = np.array([m1 * gr * l1 * c1 + m2 * gr * (l1 * c1 + l2 * c12), m2 * gr * l2 * c12])
    return H, g


def _thesis_torques(q, qd, qdd, m1, m2, l1, l2, gr):
    """tau_1, tau_2 exactly as printed at the start of thesis 2.2."""
    c1, c2, s2, c12 = math.cos(q[0]), math.cos(q[1]), math.sin(q[1]), math.cos(q[0] + q[1])
    t1 = (
        m1 * l1**2 * qdd[0]
        + m2 * l1**2 * qdd[0]
        + m2 * l2**2 * (qdd[0] + qdd[1])
        + m2 * l1 * l2 * (c2 * (2 * qdd[0] + qdd[1]) - s2 * (2 * qd[0] * qd[1] + qd[1] ** 2))
        + (m1 + m2) * gr * l1 * c1
        + m2 * gr * l2 * c12
    )
    t2 = m2 * l2**2 * (qdd[0] + qdd[1]) + m2 * l1 * l2 * (c2 * qdd[0] + s2 * qd[0] ** 2) + m2 * gr * l2 * c12
    return np.array([t1, t2])


@pytest.mark.parametrize("parameterisation", ["lumped", "masses"])
@SETTINGS
@given(q=vec(2, -PI, PI), v=vec(2, -3, 3), a=vec(2, -10, 10))
def test_point_mass_closed_forms_default_params(parameterisation, q, v, a):
    model = two_link_point_mass(parameterisation=parameterisation)
    H, g = _point_mass_H_g(q, 1.0, 1.0, 1.0, 1.0, GRAVITY)
    np.testing.assert_allclose(model.H(q), H, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(model.g(q), g, rtol=1e-14, atol=1e-13)
    np.testing.assert_allclose(model.F, np.zeros((2, 2)), atol=0)
    tau = _thesis_torques(q, v, a, 1.0, 1.0, 1.0, 1.0, GRAVITY)
    np.testing.assert_allclose(model.inverse_dynamics(q, v, a), tau, rtol=1e-12, atol=1e-10)


PM_PARAMS = TwoLinkPointMassParams(m1=2.3, m2=0.7, l1=0.8, l2=0.55, gravity=9.81)


@SETTINGS
@given(q=vec(2, -PI, PI), v=vec(2, -3, 3), a=vec(2, -10, 10))
def test_point_mass_closed_forms_other_params(q, v, a):
    p = PM_PARAMS
    for parameterisation in ("lumped", "masses"):
        model = two_link_point_mass(p, parameterisation=parameterisation)
        H, g = _point_mass_H_g(q, p.m1, p.m2, p.l1, p.l2, p.gravity)
        np.testing.assert_allclose(model.H(q), H, rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(model.g(q), g, rtol=1e-14, atol=1e-13)
        tau = _thesis_torques(q, v, a, p.m1, p.m2, p.l1, p.l2, p.gravity)
        np.testing.assert_allclose(model.inverse_dynamics(q, v, a), tau, rtol=1e-12, atol=1e-10)


def _thesis_lumped_regressor(q, qd, qdd):
    """The 2 x 6 regressor of 2.2, with row 1 column 4 corrected to -s2 (SPEC 10)."""
    c1, c2, s2, c12 = math.cos(q[0]), math.cos(q[1]), math.sin(q[1]), math.cos(q[0] + q[1])
    return np.array(
        [
            [qdd[0], qdd[0], qdd[0] + qdd[1], c2 * (2 * qdd[0] + qdd[1]) - s2 * (qd[1] ** 2 + 2 * qd[0] * qd[1]), c1, c12],
            [0.0, 0.0, qdd[0] + qdd[1], c2 * qdd[0] + s2 * qd[0] ** 2, 0.0, c12],
        ]
    )


@pytest.mark.parametrize("params", [TwoLinkPointMassParams(), PM_PARAMS], ids=["default", "other"])
@SETTINGS
@given(q=vec(2, -PI, PI), v=vec(2, -3, 3), a=vec(2, -10, 10))
def test_point_mass_lumped_regressor_is_thesis_2x6(params, q, v, a):
    model = two_link_point_mass(params)
    p = params
    a_thesis = np.array(
        [p.m1 * p.l1**2, p.m2 * p.l1**2, p.m2 * p.l2**2, p.m2 * p.l1 * p.l2, (p.m1 + p.m2) * p.gravity * p.l1, p.m2 * p.gravity * p.l2]
    )
    np.testing.assert_allclose(model.theta, a_thesis, rtol=1e-15)
    Y = _thesis_lumped_regressor(q, v, a)
    np.testing.assert_allclose(model.regressor(q, v, a), Y, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(Y @ a_thesis, _thesis_torques(q, v, a, p.m1, p.m2, p.l1, p.l2, p.gravity), rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("params", [TwoLinkPointMassParams(), PM_PARAMS], ids=["default", "other"])
@SETTINGS
@given(q=vec(2, -PI, PI), v=vec(2, -3, 3), a=vec(2, -10, 10))
def test_point_mass_masses_split_is_thesis_Yk_Yu(params, q, v, a):
    """m1 known, m2 unknown: Y_k m1 + Y_u m2 = tau, with the thesis's Y_u and Y_k (the
    printed Y_k lacks the l1^2 on theta1'' - it only agrees for l1 = 1 m)."""
    p = params
    model = two_link_point_mass(p, parameterisation="masses")
    assert model.param_names == ("m1", "m2") and model.unknown == ("m2",)
    np.testing.assert_allclose(model.theta, [p.m1, p.m2])
    l1, l2, gr = p.l1, p.l2, p.gravity
    c1, c2, s2, c12 = math.cos(q[0]), math.cos(q[1]), math.sin(q[1]), math.cos(q[0] + q[1])
    Y_k = np.array([[l1**2 * a[0] + gr * l1 * c1], [0.0]])
    Y_u = np.array(
        [
            [
                l1**2 * a[0]
                + l2**2 * (a[0] + a[1])
                + l1 * l2 * c2 * (2 * a[0] + a[1])
                - l1 * l2 * s2 * (2 * v[0] * v[1] + v[1] ** 2)
                + gr * (l1 * c1 + l2 * c12)
            ],
            [l2**2 * (a[0] + a[1]) + l1 * l2 * (c2 * a[0] + s2 * v[0] ** 2) + gr * l2 * c12],
        ]
    )
    got_k, got_u = model.split_regressor(q, v, a)
    np.testing.assert_allclose(got_k, Y_k, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(got_u, Y_u, rtol=1e-13, atol=1e-12)
    tau = _thesis_torques(q, v, a, p.m1, p.m2, l1, l2, gr)
    np.testing.assert_allclose(got_k @ [p.m1] + got_u @ [p.m2], tau, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(model.inverse_dynamics(q, v, a), tau, rtol=1e-12, atol=1e-10)


def test_point_mass_lumped_split_known_params_do_not_depend_on_m2():
    """2.2's split treats m2 as unknown: every 'known' lumped parameter must not change with m2."""
    base = two_link_point_mass(TwoLinkPointMassParams(m2=1.0))
    other = two_link_point_mass(TwoLinkPointMassParams(m2=2.5))
    changed = {name for name, x, y in zip(base.param_names, base.theta, other.theta) if x != y}
    assert changed <= set(base.unknown), f"known parameters {changed - set(base.unknown)} depend on m2"


def test_planar_batched_theta_equals_loop():
    model = rovo.models.load("puma560-2dof")
    rng = np.random.default_rng(1)
    thetas = model.theta * rng.uniform(0.8, 1.2, (4, len(model.theta)))
    q = rng.uniform(-PI, PI, (4, 2))
    v = rng.uniform(-3, 3, (4, 2))
    tau = rng.uniform(-50, 50, (4, 2))
    batched = model.with_theta(thetas).fdyn(q, v, tau)
    one_state = model.with_theta(thetas).fdyn(q[0], v[0], tau[0])  # the parameter batch broadcasts over one state
    assert one_state.shape == (4, 2)
    for b in range(4):
        np.testing.assert_allclose(batched[b], model.with_theta(thetas[b]).fdyn(q[b], v[b], tau[b]), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(one_state[b], model.with_theta(thetas[b]).fdyn(q[0], v[0], tau[0]), rtol=1e-13, atol=1e-13)



@pytest.mark.parametrize("key", PLANAR_KEYS)
@pytest.mark.parametrize("batch", [(1,), (4,), (8,), (9,), (1000,)])
def test_planar_fdyn_per_sample_and_array_paths_agree(key, batch, monkeypatch):
    """A small batch runs the closed form sample by sample on floats, a large one on arrays (rovo.models.componentwise)."""
    model = MODELS[key]
    rng = np.random.default_rng(2)
    q, v, tau = rng.uniform(-PI, PI, batch + (2,)), rng.uniform(-3, 3, batch + (2,)), rng.uniform(-50, 50, batch + (2,))
    default = model.fdyn(q, v, tau)
    monkeypatch.setattr(componentwise, "SMALL_BATCH", 0)
    np.testing.assert_allclose(default, model.fdyn(q, v, tau), rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(default, ArmModel.fdyn(model, q, v, tau), rtol=1e-12, atol=1e-12)  # the generic solve
    monkeypatch.undo()
    q[0, 1] = np.inf  # math raises here: the small batch falls back to arrays and gives nan
    with np.errstate(invalid="ignore"):
        out = model.fdyn(q, v, tau)
    assert np.isnan(out[0]).all() and np.isfinite(out[1:]).all()


# ----------------------------------------------------------------------------- servo (SPEC 1.1)


def test_servo_state_space():
    model = rovo.models.load("servo")
    m, b = 1.166, 4.54
    np.testing.assert_allclose(model.A, [[0.0, 1.0], [0.0, -b / m]], rtol=1e-15)
    np.testing.assert_allclose(model.B, [[0.0], [1.0 / m]], rtol=1e-15)
    assert model.B.shape == (2, 1)
    np.testing.assert_allclose(model.H([0.3]), [[m]])
    np.testing.assert_allclose(model.F, [[b]])


@SETTINGS
@given(q=st.floats(-PI, PI), v=st.floats(-3, 3), u=st.floats(-50, 50))
def test_servo_fdyn_is_state_space(q, v, u):
    params = ServoParams(m=0.7, b=2.0)
    model = rovo.models.LinearServo(params)
    xdot = model.A @ np.array([q, v]) + model.B[:, 0] * u
    assert xdot[0] == v
    np.testing.assert_allclose(model.fdyn([q], [v], [u]), [(u - 2.0 * v) / 0.7], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(model.fdyn([q], [v], [u]), xdot[1:], rtol=1e-13, atol=1e-13)


# ----------------------------------------------------------------------------- registry


def test_load_unknown_name_lists_models():
    with pytest.raises(ValueError) as info:
        rovo.models.load("nope")
    msg = str(info.value)
    assert "nope" in msg
    for name in ("puma560-2dof", "two-link-point-mass", "servo"):
        assert name in msg


@pytest.mark.parametrize("name", ["puma560-2dof", "two-link-point-mass", "servo"])
def test_load_returns_named_model(name):
    model = rovo.models.load(name)
    assert model.name == name
    assert model.n_dof == (1 if name == "servo" else 2)


# ----------------------------------------------------------------------------- declared capabilities


def test_capabilities_are_declared_not_sniffed():
    from rovo.models.parameterisation import Parameterised

    for name in rovo.models.REGISTRY:
        model = rovo.models.load(name)
        assert model.has_regressor == isinstance(model, Parameterised)
        assert model.has_kinematics == (name == "puma560-3dof-planar")
    three = rovo.models.load("puma560-3dof-planar")
    assert not three.has_regressor
    with pytest.raises(ValueError, match="no kinematics"):
        rovo.models.load("puma560-2dof").jacobian_dot(np.zeros(2), np.zeros(2))


def test_servo_is_parameterised():
    servo = rovo.models.load("servo")
    assert servo.param_names == ("m", "b") and servo.unknown == ()
    assert servo.parameter_groups == {"all": ("m", "b"), "base": ("m", "b")}
    heavier = servo.with_theta([2.0, 1.0])
    assert (heavier.params.m, heavier.params.b) == (2.0, 1.0) and heavier.tau_max == servo.tau_max
    np.testing.assert_allclose(heavier.regressor([0.0], [3.0], [5.0]) @ heavier.theta, [2.0 * 5.0 + 1.0 * 3.0])
    with pytest.raises(ValueError, match="theta"):
        servo.with_theta([1.0, 2.0, 3.0])


def test_puma_two_dof_models_are_referenced_at_the_middle_of_the_test_motion():
    from rovo.observers.reduced_order import STIFF_THRESHOLD, resolve_discretisation

    for name in ("puma560-2dof", "puma560-2dof-payload"):
        model = rovo.models.load(name)
        np.testing.assert_array_equal(model.q_reference, np.deg2rad([45.0, 60.0]))
        np.testing.assert_array_equal(model.with_theta(model.theta).q_reference, model.q_reference)
        # the rate at the new reference is within 5 % of that at q = 0, far below the stiff rule at the thesis's periods
        rate_zero = np.max(np.abs(np.linalg.eigvals(np.linalg.solve(model.H(np.zeros(2)), model.F))))
        assert model.damping_rate == pytest.approx(rate_zero, rel=0.05)
        for dt in (0.0025, 0.004, 0.01):
            assert model.damping_rate * dt < STIFF_THRESHOLD
            assert resolve_discretisation("auto", model.damping_rate, dt) == "zoh"
    assert np.all(rovo.models.load("two-link-point-mass").q_reference == 0)
