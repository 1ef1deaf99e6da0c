"""A payload added to a model (rovo.models.add_payload), against models built independently.

URDF arms: Pinocchio's own model of the same file with the payload's
inertia added to the body that carries the payload link. The PUMA of 4.4.1:
its printed closed form with the payload's mass added to a9.
"""

from __future__ import annotations


import numpy as np
import pytest

import rovo
from rovo.models import add_payload

PUMA_URDF = rovo.models.urdf_path("puma560-2dof")


def puma_payload_closed_form(a9: float, q, v, a):
    """H(q) and the inverse dynamics of 4.4.1 as printed, with the payload-model constants."""
    p = rovo.models.Puma560PayloadParams()
    c1, c2, s2, c12 = np.cos(q[0]), np.cos(q[1]), np.sin(q[1]), np.cos(q[0] + q[1])
    H = np.array([[p.a1 + 2 * p.a2 * c2 + (p.p1 + 2 * p.p2 * c2) * a9, p.a3 + p.a2 * c2 + (p.p3 + p.p2 * c2) * a9],
                  [p.a3 + p.a2 * c2 + (p.p3 + p.p2 * c2) * a9, p.a7 + p.p3 * a9]])
    C = s2 * (p.a2 + p.p2 * a9) * np.array([[-v[1], -(v[0] + v[1])], [v[0], 0.0]])
    g = np.array([p.a5 * c1 + p.a6 * c12 + (p.p4 * c1 + p.p5 * c12) * a9, p.a6 * c12 + p.p5 * c12 * a9])
    return H, H @ a + C @ v + np.array([p.a4, p.a8]) * v + g


def test_a_payload_on_the_puma_adds_its_mass_to_a9():
    model = rovo.models.load("puma560-2dof-payload")
    loaded = add_payload(model, 2.5)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, v, a = rng.uniform(-2, 2, (3, 2))
        H, tau = puma_payload_closed_form(1.25 + 2.5, q, v, a)
        np.testing.assert_allclose(loaded.H(q), H, rtol=1e-12)
        np.testing.assert_allclose(loaded.inverse_dynamics(q, v, a), tau, rtol=1e-12)
    assert model.theta[8] == 1.25  # the model given is left as it was


def urdf_with_payload_by_pinocchio(path, link: str, mass: float, com):
    """Pinocchio's model of ``path`` with a point mass added to the body of ``link``, built without rovo."""
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromUrdf(str(path))
    frame = model.frames[model.getFrameId(link)]
    point = pin.Inertia(mass, np.asarray(com, dtype=float), np.zeros((3, 3)))
    model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + frame.placement.act(point)
    return model, model.createData()


def arms():
    out = [("puma-urdf", PUMA_URDF, (0.05, 0.0, 0.01))]
    try:
        from rovo.models.urdf import example_robot

        out.append(("ur5", example_robot("ur5"), (0.02, -0.01, 0.06)))
    except ImportError:
        pass
    return out


@pytest.mark.parametrize("name, path, com", arms(), ids=[a[0] for a in arms()])
def test_a_payload_on_a_urdf_arm_is_pinocchios_link_inertia_plus_the_payload(name, path, com):
    pin = pytest.importorskip("pinocchio")
    arm = rovo.models.from_urdf(path)
    loaded = add_payload(arm, 1.7, com)
    reference, data = urdf_with_payload_by_pinocchio(path, arm.payload_link, 1.7, com)
    assert tuple(reference.names[1:]) == loaded.joint_names and reference.nq == loaded.n_dof
    rng = np.random.default_rng(5)
    for _ in range(4):
        q, v, a = rng.uniform(-1.5, 1.5, (3, loaded.n_dof))
        M = pin.crba(reference, data, q)
        np.testing.assert_allclose(loaded.H(q), np.triu(M) + np.triu(M, 1).T, atol=1e-10)  # crba's upper triangle is the reference
        friction = v @ loaded.F.T
        np.testing.assert_allclose(loaded.inverse_dynamics(q, v, a) - friction, pin.rnea(reference, data, q, v, a), atol=1e-9)
    assert not np.allclose(arm.H(q), loaded.H(q))
    np.testing.assert_array_equal(loaded.theta[-10:], 0.0)  # the adaptive law's payload parameters stay free


@pytest.mark.parametrize("model, args, words", [
    ("puma560-2dof-payload", (0.0,), "mass must be finite and > 0"),
    ("puma560-2dof-payload", (float("nan"),), "mass must be finite and > 0"),
    ("puma560-2dof-payload", ("heavy",), "mass must be a number"),
    ("puma560-2dof-payload", (1.0, (0.0, 0.1, 0.0)), "model 'puma560-2dof-payload' fixes where its payload sits"),
    ("puma560-2dof-payload", (1.0, (0.0, 0.1)), "com must be three finite numbers"),
    ("puma560-2dof", (1.0,), "model 'puma560-2dof' has no place for a payload"),
    ("servo", (1.0,), "model 'servo' has no place for a payload"),
])
def test_a_payload_the_model_cannot_take_is_a_clear_error(model, args, words):
    with pytest.raises(ValueError, match=words.replace("(", r"\(")):
        add_payload(rovo.models.load(model), *args)


def test_a_wrapped_or_reparameterised_urdf_arm_is_refused():
    pytest.importorskip("pinocchio")
    arm = rovo.models.from_urdf(PUMA_URDF)
    with pytest.raises(ValueError, match="has no place for a payload"):
        add_payload(rovo.models.with_friction_offset(arm), 1.0)  # its with_payload would drop the wrapper
    with pytest.raises(ValueError, match="parameters other than its URDF's"):
        add_payload(arm.with_theta(arm.theta * 1.1), 1.0)  # with_payload would drop the new parameters
