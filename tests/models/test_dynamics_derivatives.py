"""Forward-dynamics Jacobians and the inertia product of the models, against finite differences and H(q)a."""

from __future__ import annotations

import numpy as np
import pytest

import rovo
from rovo.models import FrictionOffset, LinearServo
from rovo.models.base import ArmModel

STEP = 1e-6


def central_difference(f, x):
    """Jacobian of ``f`` at ``x`` (batched over leading axes) by central differences: ``[..., i, j] = df_i/dx_j``."""
    cols = []
    for j in range(x.shape[-1]):
        dx = np.zeros(x.shape[-1])
        dx[j] = STEP
        cols.append((f(x + dx) - f(x - dx)) / (2 * STEP))
    return np.stack(cols, -1)


def samples(model, rng, batch=(4,)):
    n = model.n_dof
    q = model.q_reference + 0.5 * rng.standard_normal(batch + (n,))
    v = rng.standard_normal(batch + (n,))
    tau = model.inverse_dynamics(q, v, rng.standard_normal(batch + (n,)))
    return q, v, tau


def urdf(name, **options):
    pytest.importorskip("pinocchio")
    from rovo.models.urdf import example_robot, from_urdf

    return from_urdf(example_robot(name), **options)


MODELS = {
    "puma560-2dof": lambda: rovo.models.load("puma560-2dof"),
    "puma560-2dof-payload": lambda: rovo.models.load("puma560-2dof-payload"),
    "two-link-point-mass": lambda: rovo.models.load("two-link-point-mass"),
    "servo": LinearServo,
    "ur5-coulomb": lambda: urdf("ur5", coulomb=[2.0] * 6),
    "panda": lambda: urdf("panda"),
    # what identification adds: Coulomb friction (slow smoothing, so that the slope matters) and offsets
    "puma560-2dof-friction-offset": lambda: FrictionOffset(rovo.models.load("puma560-2dof"), coulomb=[5.0, 2.0],
                                                           offset=[1.5, -0.7], coulomb_velocity=0.8),
    "ur5-coulomb-offset": lambda: FrictionOffset(urdf("ur5", coulomb=[2.0] * 6), offset=[0.3, -0.2, 0.1, 0.0, 0.1, -0.1]),
}


def check_jacobians(model, q, v, tau, e, derivatives, forward, atol):
    dq, dv, dtau = derivatives
    for got, wrt, f in ((dq, q, lambda x: forward(x, v, tau)), (dv, v, lambda x: forward(q, x, tau)),
                        (dtau, tau, lambda x: forward(q, v, x))):
        assert got.shape == q.shape + (model.n_dof,)
        np.testing.assert_allclose(got, central_difference(f, wrt), rtol=1e-6, atol=atol)


@pytest.mark.parametrize("name", list(MODELS))
def test_forward_dynamics_jacobians_match_finite_differences(name):
    model = MODELS[name]()
    q, v, tau = samples(model, np.random.default_rng(1))
    scale = np.max(np.abs(model.fdyn(q, v, tau))) + 1.0
    check_jacobians(model, q, v, tau, None, model.fdyn_derivatives(q, v, tau), model.fdyn, 1e-6 * scale)


@pytest.mark.parametrize("name", list(MODELS))
def test_damped_jacobians_match_finite_differences_and_the_generic_default(name):
    model = MODELS[name]()
    rng = np.random.default_rng(2)
    q, v, tau = samples(model, rng)
    e = rng.uniform(0.0, 0.5, model.n_dof) * np.diagonal(model.H(model.q_reference))
    forward = lambda q, v, tau: model.fdyn_damped(q, v, tau, e)  # noqa: E731
    got = model.fdyn_damped_derivatives(q, v, tau, e)
    check_jacobians(model, q, v, tau, e, got, forward, 1e-6 * (np.max(np.abs(forward(q, v, tau))) + 1.0))
    # the base class's conversion from the undamped Jacobians gives the same
    for a, b in zip(got, ArmModel.fdyn_damped_derivatives(model, q, v, tau, e)):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)
    # the one-sample form: the damped acceleration and the same Jacobians
    a0, *point = model.fdyn_damped_derivatives_point(q[0], v[0], tau[0], e)
    np.testing.assert_allclose(a0, forward(q[0], v[0], tau[0]), rtol=1e-12, atol=1e-10)
    for a, b in zip(point, got):
        np.testing.assert_allclose(a, b[0], rtol=1e-12, atol=1e-10)


def test_velocity_jacobian_of_the_planar_arm_is_two_coriolis_plus_friction():
    """Property 3 in the Jacobian: d(C(q,v)v)/dv = 2C(q, v), so dq̈/dv = -H^{-1}(2C + F)."""
    model = rovo.models.load("puma560-2dof")
    q, v, tau = samples(model, np.random.default_rng(3))
    _, dv, dtau = model.fdyn_derivatives(q, v, tau)
    np.testing.assert_allclose(dtau, np.linalg.inv(model.H(q)), rtol=1e-12)
    np.testing.assert_allclose(dv, -np.linalg.solve(model.H(q), 2 * model.C(q, v) + model.F), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("name", list(MODELS))
def test_inertia_product_is_H_times_a(name):
    model = MODELS[name]()
    q, _, a = samples(model, np.random.default_rng(4))
    expected = np.einsum("...ij,...j->...i", model.H(q), a)
    np.testing.assert_allclose(model.inertia_product(q, a), expected, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(model.inertia_product_point(q[0].tolist(), a[0].tolist()), expected[0], rtol=1e-12, atol=1e-10)


def test_a_model_without_derivatives_says_so():
    model = rovo.models.load("puma560-3dof-planar")
    q = np.zeros(3)
    with pytest.raises(ValueError, match="puma560-3dof-planar.*no forward-dynamics derivatives"):
        model.fdyn_derivatives(q, q, q)
