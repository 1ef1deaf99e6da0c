"""The built-in models by name, and URDF arms by path: :func:`load`, :func:`from_urdf`."""

from __future__ import annotations

from collections.abc import Callable
from os import PathLike

from rovo.models.base import ArmModel
from rovo.models.puma560_2dof import puma560_2dof
from rovo.models.puma560_3dof import Puma560ThreeDof
from rovo.models.puma560_payload import puma560_payload
from rovo.models.servo import LinearServo
from rovo.models.two_link_point_mass import two_link_point_mass

REGISTRY: dict[str, Callable[[], ArmModel]] = {
    "puma560-2dof": puma560_2dof,
    "puma560-2dof-payload": puma560_payload,
    "puma560-3dof-planar": Puma560ThreeDof,
    "two-link-point-mass": two_link_point_mass,
    "servo": LinearServo,
}


def load(name: str) -> ArmModel:
    """Return the model registered under ``name`` with its thesis parameters.

    ``name`` may also be the path of a URDF file (ending in ``.urdf``): the
    arm is then loaded by :func:`from_urdf` with the file's own damping.

    Raises
    ------
    ValueError
        If ``name`` is not a registered model; the message lists the names.
    """
    if isinstance(name, (str, PathLike)) and str(name).lower().endswith(".urdf"):
        from rovo.models.urdf import from_urdf

        return from_urdf(name)
    if not isinstance(name, str) or name not in REGISTRY:
        raise ValueError(f"model must be one of {sorted(REGISTRY)} or a path to a .urdf file, got {name!r}")
    return REGISTRY[name]()


def from_urdf(path, **options) -> ArmModel:
    """A URDF arm through Pinocchio: :func:`rovo.models.urdf.from_urdf` (needs the ``urdf`` extra)."""
    from rovo.models.urdf import from_urdf as _from_urdf

    return _from_urdf(path, **options)
