"""Arm models: parameters plus pure functions of the state, batched over leading axes.

``load(name)`` returns a model by its registry name: ``"puma560-2dof"``
(3.5.1), ``"puma560-2dof-payload"`` (4.4.1, payload mass unknown),
``"puma560-3dof-planar"`` (5.4.1, with kinematics),
``"two-link-point-mass"`` (2.2), ``"servo"`` (1.1).
Any other arm: ``from_urdf(path)`` (or ``load("arm.urdf")``), a Pinocchio model
of a URDF file (:mod:`rovo.models.urdf`, the ``urdf`` extra). An identified
model (``rovo identify --out DIR``): ``load_identified("DIR/model.json")``
(:mod:`rovo.models.identified`). A payload: ``add_payload(model, mass, com)``;
one that must leave the parameters an adaptive law estimates as they are:
``add_known_payload(model, mass, com)``.
"""

from __future__ import annotations

from rovo.models.base import ArmModel
from rovo.models.catalogue import CATALOGUE, REGISTRY, Robot, from_urdf, load, load_urdf, urdf_path
from rovo.models.friction_offset import FrictionOffset, with_friction_offset
from rovo.models.identified import load_identified
from rovo.models.parameterisation import LinearParameterisation
from rovo.models.payload import PayloadSetsUnknown, add_known_payload, add_payload
from rovo.models.planar_two_link import PlanarTwoLink
from rovo.models.puma560_2dof import Puma560TwoDofParams, puma560_2dof
from rovo.models.puma560_3dof import Puma560ThreeDof, Puma560ThreeDofParams
from rovo.models.puma560_payload import Puma560PayloadParams, puma560_payload
from rovo.models.servo import LinearServo, ServoParams
from rovo.models.two_link_point_mass import TwoLinkPointMassParams, two_link_point_mass

__all__ = [
    "add_known_payload",
    "add_payload",
    "ArmModel",
    "CATALOGUE",
    "FrictionOffset",
    "from_urdf",
    "LinearParameterisation",
    "LinearServo",
    "load",
    "load_identified",
    "load_urdf",
    "PayloadSetsUnknown",
    "PlanarTwoLink",
    "puma560_2dof",
    "puma560_payload",
    "Puma560PayloadParams",
    "Puma560ThreeDof",
    "Puma560ThreeDofParams",
    "Puma560TwoDofParams",
    "REGISTRY",
    "Robot",
    "ServoParams",
    "two_link_point_mass",
    "TwoLinkPointMassParams",
    "urdf_path",
    "with_friction_offset",
]
