"""A payload added to an arm's model: :func:`add_payload`."""

from __future__ import annotations

import math

import numpy as np

from rovo.models.base import ArmModel
from rovo.models.parameterisation import Parameterised

__all__ = ["add_payload"]


def add_payload(model: ArmModel, mass: float, com=None) -> ArmModel:
    """The model of ``model`` holding a point payload of ``mass`` kg.

    A URDF arm (:class:`~rovo.models.urdf.UrdfModel`) carries it on its
    ``payload_link``, at ``com`` (m, in that link's frame; default its
    origin), through :meth:`~rovo.models.urdf.UrdfModel.with_payload`: the
    payload is merged into the link's body and the ``payload.*`` parameters
    an adaptive law estimates stay 0. A model whose parameterisation names a
    ``payload_mass`` parameter (``puma560-2dof-payload``: ``a9``, a point
    mass at the last link's centre of mass) gets the mass added to that
    parameter; the model fixes where it sits, so it takes no ``com``.

    Parameters
    ----------
    model : ArmModel
        The arm.
    mass : float
        Payload mass (kg), finite and > 0.
    com : array_like, shape (3,), optional
        Its centre of mass in the payload link's frame (m); URDF arms only.

    Returns
    -------
    ArmModel

    Raises
    ------
    ValueError
        For a mass that is not finite and > 0, a ``com`` that is not three
        finite numbers or is given for a model that fixes the payload's
        place, a URDF model whose parameters were changed (``with_theta``),
        or a model that has no place for a payload (the message names it;
        a wrapped model, such as an identified one, is one).
    """
    try:
        mass = float(mass)
    except (TypeError, ValueError):
        raise ValueError(f"mass must be a number of kg, got {mass!r}") from None
    if not (math.isfinite(mass) and mass > 0):
        raise ValueError(f"mass must be finite and > 0 (kg), got {mass!r}")
    if com is not None:
        com = np.asarray(com, dtype=float)
        if com.shape != (3,) or not np.all(np.isfinite(com)):
            raise ValueError(f"com must be three finite numbers (m), got {com.tolist()}")
    from rovo.models.urdf.model import UrdfModel  # no Pinocchio import until a URDF model exists

    if isinstance(model, UrdfModel):
        if not np.array_equal(model.theta, model.parameterisation.theta):
            raise ValueError(f"model {model.name!r} has parameters other than its URDF's (with_theta): a payload "
                             "is added to the URDF arm itself; add it first, then change the parameters")
        return model.with_payload(mass, (0.0, 0.0, 0.0) if com is None else tuple(com.tolist()))
    name = model.parameterisation.payload_mass if isinstance(model, Parameterised) else None
    if name is None:
        raise ValueError(f"model {model.name!r} has no place for a payload: payloads go on URDF arms (their "
                         "payload_link) and on models with a payload-mass parameter (puma560-2dof-payload)")
    if com is not None:
        raise ValueError(f"model {model.name!r} fixes where its payload sits (its parameter {name} is a point "
                         "mass at a point of the model): give the mass alone, no com")
    theta = np.array(model.theta, dtype=float)
    theta[..., model.param_names.index(name)] += mass
    return model.with_theta(theta)
