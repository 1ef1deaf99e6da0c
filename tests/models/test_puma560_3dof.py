"""The 3-DOF PUMA's closed forms (5.4.1) against independent references, on both evaluation paths.

References written out here: the Christoffel form built from the analytic
:math:`\\partial H/\\partial q` (2.8), Properties 3 and 4, the generic
base-class forward dynamics (``np.linalg.solve``), finite differences of
:math:`H` and of the potential energy, and :math:`J^T F_{ext}` with the
whole force vector. Each is checked on small batches (evaluated sample by
sample on floats) and on large ones (on arrays), see
:mod:`rovo.models.componentwise`.
"""

from __future__ import annotations

import numpy as np
import pytest

import rovo
from rovo.sim.environment import Wall, contact_torque
from rovo.models import componentwise
from rovo.models.base import ArmModel

MODEL = rovo.models.load("puma560-3dof-planar")
P = MODEL.params
RTOL = 1e-12
# (1,) and (4,): the per-sample path; (3, 4) and (1000,): the array path
SHAPES = [(), (1,), (4,), (3, 4), (1000,)]


def _state(shape, seed=0):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, shape + (3,)), rng.uniform(-3.0, 3.0, shape + (3,)),
            rng.uniform(-50.0, 50.0, shape + (3,)), rng.uniform(0.0, 1.0, shape + (3,)))


def _close(actual, desired, rtol=RTOL):
    """Agreement to ``rtol`` relative to the reference's largest entry."""
    scale = max(np.abs(desired).max(), 1e-300) if np.size(desired) else 1.0
    np.testing.assert_allclose(actual, desired, rtol=0, atol=rtol * scale)


def _christoffel(q, v):
    """:math:`C_{kj} = \\sum_i \\tfrac12(\\partial_iH_{kj} + \\partial_jH_{ki} - \\partial_kH_{ij})v_i` from ``MODEL.dH``."""
    dH = MODEL.dH(q)
    return 0.5 * (np.einsum("...ikj,...i->...kj", dH, v) + np.einsum("...jki,...i->...kj", dH, v)
                  - np.einsum("...kij,...i->...kj", dH, v))


def _potential(q):
    """Potential energy (J) of the three links, gravity along -y (module docstring of the model)."""
    t1, t12, t123 = q[..., 0], q[..., 0] + q[..., 1], q.sum(axis=-1)
    y1 = P.r_x1 * np.sin(t1) + P.r_y1 * np.cos(t1)
    y2 = P.a1 * np.sin(t1) + P.r_x2 * np.sin(t12)
    y3 = P.a1 * np.sin(t1) + P.a2 * np.sin(t12) + P.r_x3 * np.sin(t123)
    return P.gravity * (P.m1 * y1 + P.m2 * y2 + P.m3 * y3)


def _central_difference(f, q, eps=1e-6):
    """``[..., i, ...]``: :math:`\\partial f/\\partial q_i` by central differences."""
    return np.stack([(f(q + eps * e) - f(q - eps * e)) / (2 * eps) for e in np.eye(3)], axis=q.ndim - 1)


@pytest.mark.parametrize("shape", SHAPES)
def test_C_and_bias_equal_the_christoffel_form_from_dH(shape):
    q, v, _, _ = _state(shape)
    C = _christoffel(q, v)
    _close(MODEL.C(q, v), C)
    _close(MODEL.bias(q, v), np.einsum("...kj,...j->...k", C, v) + v @ MODEL.F.T + MODEL.g(q))


@pytest.mark.parametrize("shape", SHAPES)
def test_dH_and_g_by_finite_differences(shape):
    q, _, _, _ = _state(shape, seed=1)
    np.testing.assert_allclose(MODEL.dH(q), _central_difference(MODEL.H, q), atol=1e-8)
    np.testing.assert_allclose(MODEL.g(q), _central_difference(_potential, q), atol=1e-7)


@pytest.mark.parametrize("shape", SHAPES)
def test_properties_3_and_4(shape):
    q, x, _, _ = _state(shape, seed=2)
    xi = _state(shape, seed=3)[1]
    C = MODEL.C(q, x)
    _close(np.einsum("...kj,...j->...k", C, xi), np.einsum("...kj,...j->...k", MODEL.C(q, xi), x))
    Hdot = np.einsum("...ikj,...i->...kj", MODEL.dH(q), x)
    S = Hdot - 2 * C
    _close(S, -np.swapaxes(S, -1, -2), rtol=1e-13)


@pytest.mark.parametrize("shape", SHAPES)
def test_forward_dynamics_equal_the_generic_solve(shape):
    q, v, tau, e = _state(shape, seed=4)
    _close(MODEL.fdyn(q, v, tau), ArmModel.fdyn(MODEL, q, v, tau))
    _close(MODEL.fdyn_damped(q, v, tau, e), ArmModel.fdyn_damped(MODEL, q, v, tau, e))
    _close(MODEL.inverse_dynamics(q, v, MODEL.fdyn(q, v, tau)), tau, rtol=1e-11)


def test_H_is_symmetric_positive_definite_and_independent_of_q1():
    q, _, _, _ = _state((200,), seed=5)
    H = MODEL.H(q)
    np.testing.assert_array_equal(H, np.swapaxes(H, -1, -2))
    assert np.linalg.eigvalsh(H).min() > 0
    np.testing.assert_array_equal(MODEL.H(q + [1.0, 0.0, 0.0]), H)
    np.testing.assert_array_equal(MODEL.dH(q)[..., 0, :, :], 0.0)


@pytest.mark.parametrize("name,args", [
    ("H", "q"), ("dH", "q"), ("C", "qv"), ("bias", "qv"), ("g", "q"), ("fdyn", "qvt"), ("fdyn_damped", "qvte"),
    ("forward_kinematics", "q"), ("jacobian", "q"), ("jacobian_dot", "qv"),
])
def test_per_sample_and_array_paths_agree_and_equal_a_loop(name, args, monkeypatch):
    state = dict(zip("qvte", _state((5,), seed=6)))
    fn = getattr(MODEL, name)
    per_sample = fn(*(state[a] for a in args))
    monkeypatch.setattr(componentwise, "SMALL_BATCH", 0)
    arrays = fn(*(state[a] for a in args))
    _close(per_sample, arrays, rtol=1e-14)
    for b in range(5):
        _close(arrays[b], fn(*(state[a][b] for a in args)), rtol=1e-14)


def test_point_forms_equal_the_batched_ones():
    q, v, tau, e = _state((), seed=7)
    point = MODEL.fdyn_point(q.tolist(), v.tolist(), tau.tolist())
    assert isinstance(point, list) and all(isinstance(x, float) for x in point)
    _close(point, MODEL.fdyn(q, v, tau), rtol=1e-15)
    _close(MODEL.fdyn_damped_point(q.tolist(), v.tolist(), tau.tolist(), e.tolist()), MODEL.fdyn_damped(q, v, tau, e), rtol=1e-15)


def test_broadcast_arguments_take_the_array_path():
    q, v, tau, _ = _state((4,), seed=8)
    _close(MODEL.fdyn(q[0], v, tau), ArmModel.fdyn(MODEL, q[0], v, tau))
    _close(MODEL.C(q[0], v), _christoffel(q[0], v))


def test_non_finite_samples_give_nan_in_a_small_batch_as_in_a_large_one():
    q, v, tau, _ = _state((2,), seed=9)
    q[1, 2] = np.inf
    with np.errstate(invalid="ignore"):
        a = MODEL.fdyn(q, v, tau)
    _close(a[0], MODEL.fdyn(q[0], v[0], tau[0]), rtol=1e-15)
    assert np.isnan(a[1]).all()


@pytest.mark.parametrize("shape", [(2,), (1000,)])
def test_contact_torque_is_J_transpose_times_the_whole_force(shape):
    rng = np.random.default_rng(10)
    pose = np.stack([np.linspace(0.55, 0.75, shape[0]), rng.uniform(0.0, 0.3, shape), rng.uniform(-0.3, 0.3, shape)], -1)
    q = MODEL.inverse_kinematics(pose)  # on both sides of the wall at x = 0.65 m
    wall = Wall()
    force = wall.force(MODEL.forward_kinematics(q))
    assert 0 < np.count_nonzero(force[..., 0]) < np.prod(shape)
    _close(contact_torque(MODEL, wall, q), np.einsum("...ji,...j->...i", MODEL.jacobian(q), force))
    np.testing.assert_array_equal(force[..., 0], wall.normal_force(MODEL.forward_kinematics(q)))
    np.testing.assert_array_equal(force[..., 1:], 0.0)
    free = MODEL.inverse_kinematics(np.array([0.4, 0.2, 0.0]))
    np.testing.assert_array_equal(contact_torque(MODEL, wall, free), 0.0)
