"""Arm models: parameters plus pure functions of the state, batched over leading axes.

``load(name)`` returns a model by its registry name: ``"puma560-2dof"``
(3.5.1), ``"puma560-2dof-payload"`` (4.4.1, payload mass unknown),
``"puma560-3dof-planar"`` (5.4.1, with kinematics),
``"two-link-point-mass"`` (2.2), ``"servo"`` (1.1).
"""

from __future__ import annotations

from collections.abc import Callable

from .base import ArmModel
from .parameterisation import LinearParameterisation
from .planar_two_link import PlanarTwoLink
from .puma560_2dof import Puma560TwoDofParams, puma560_2dof
from .puma560_3dof import Puma560ThreeDof, Puma560ThreeDofParams
from .puma560_payload import Puma560PayloadParams, puma560_payload
from .servo import LinearServo, ServoParams
from .two_link_point_mass import TwoLinkPointMassParams, two_link_point_mass

REGISTRY: dict[str, Callable[[], ArmModel]] = {
    "puma560-2dof": puma560_2dof,
    "puma560-2dof-payload": puma560_payload,
    "puma560-3dof-planar": Puma560ThreeDof,
    "two-link-point-mass": two_link_point_mass,
    "servo": LinearServo,
}


def load(name: str) -> ArmModel:
    """Return the model registered under ``name`` with its thesis parameters.

    Raises
    ------
    ValueError
        If ``name`` is not a registered model; the message lists the names.
    """
    if not isinstance(name, str) or name not in REGISTRY:
        raise ValueError(f"model must be one of {sorted(REGISTRY)}, got {name!r}")
    return REGISTRY[name]()


__all__ = [
    "ArmModel",
    "LinearParameterisation",
    "LinearServo",
    "PlanarTwoLink",
    "Puma560PayloadParams",
    "Puma560ThreeDof",
    "Puma560ThreeDofParams",
    "Puma560TwoDofParams",
    "ServoParams",
    "TwoLinkPointMassParams",
    "load",
    "puma560_2dof",
    "puma560_payload",
    "two_link_point_mass",
    "REGISTRY",
]
