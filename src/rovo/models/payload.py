"""A payload added to an arm's model: :func:`add_payload`; one an estimator of the unknown parameters is told of: :func:`add_known_payload`."""

from __future__ import annotations

import math

import numpy as np

from rovo.models.base import ArmModel
from rovo.models.parameterisation import Parameterised

__all__ = ["PayloadSetsUnknown", "add_known_payload", "add_payload", "unknown_set_by"]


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


class PayloadSetsUnknown(ValueError):
    """A payload that goes into parameters an adaptive law estimates (:attr:`~rovo.models.base.ArmModel.unknown`).

    An estimator of those parameters starts them from 0, so it is not told
    of such a payload. ``parameters`` names them.
    """

    def __init__(self, model: ArmModel, parameters):
        self.parameters = tuple(parameters)
        super().__init__(f"the payload sets {', '.join(self.parameters)} of {model.name!r}, which an estimator of its "
                         "unknown parameters estimates itself (from 0)")


def unknown_set_by(model: ArmModel, loaded: ArmModel) -> tuple[str, ...]:
    """The unknown parameters of ``model`` (``model.unknown``) whose value ``loaded``, ``model`` with a payload, changes."""
    index = [model.param_names.index(name) for name in model.unknown]
    return tuple(name for name, k in zip(model.unknown, index) if loaded.theta[k] != model.theta[k])


def add_known_payload(model: ArmModel, mass: float, com=None) -> ArmModel:
    """:func:`add_payload` for an estimator of ``model``'s unknown parameters: the payload must leave them as they are.

    On ``puma560-2dof-payload`` the payload mass is the unknown ``a9``: an
    adaptive observer estimates it itself, from 0, and a payload added to
    it would be lost. On a URDF arm the payload goes into the payload
    link's body and the unknown ``payload.*`` parameters stay 0.

    Raises
    ------
    PayloadSetsUnknown
        Where the payload changes one of ``model.unknown``.
    ValueError
        As :func:`add_payload`.
    """
    loaded = add_payload(model, mass, com)
    changed = unknown_set_by(model, loaded)
    if changed:
        raise PayloadSetsUnknown(model, changed)
    return loaded
