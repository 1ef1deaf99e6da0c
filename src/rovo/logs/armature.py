r"""Whether a log's torques are motor-side: the motor inertia its torque residual asks for.

A URDF describes the links; a geared arm's drives add the motors' reflected
inertia :math:`I_a` (the *armature*) on the diagonal of :math:`H(q)`. Whether
a log's torque includes it depends on where it was measured: a motor-current
torque (motor side) pays for accelerating the rotors, a joint-torque sensor
(link side) does not. The log tells which. With the torque residual of
:mod:`rovo.logs.torque_residual` (the model without armature),

.. math::

    r_k = L\tau_k - L[\mathrm{ID}(\bar q, \dot{\bar q}, \ddot{\bar q})]_k ,

the armature that explains most of it is the least-squares slope on the
filtered acceleration :math:`A_k = L[\ddot{\bar q}_k]`,

.. math::

    \hat I_{a,k} = \max\!\Big(0, \frac{\langle r_k, A_k\rangle}{\langle A_k, A_k\rangle}\Big),

and the share of the residual it removes is
:math:`s_k = 1 - \lVert r_k - \hat I_{a,k} A_k\rVert / \lVert r_k\rVert`.
A joint's torque is taken as **motor-side** when :math:`s_k \ge`
:data:`MOTOR_SIDE_SHARE` (the rotor inertia removes a fifth of its RMS
residual or more). A link-side log of a good URDF leaves no residual in
phase with the acceleration, so :math:`s_k` stays near 0. A URDF whose link
inertias are wrong also leaves such a residual; the fitted value is then
what the model lacks on that joint, whatever its cause, and still the
armature to try. A log that cannot be filtered (too short) or barely
accelerates cannot tell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo.logs.log import Log

__all__ = ["MOTOR_SIDE_SHARE", "ArmatureEvidence", "armature_evidence"]

#: Share of a joint's RMS torque residual that the fitted armature must remove for its torque to count as motor-side.
MOTOR_SIDE_SHARE = 0.2


@dataclass(frozen=True)
class ArmatureEvidence:
    """What a log says about the armature, per joint (module docstring).

    Attributes
    ----------
    armature : ndarray, shape (n,)
        The fitted :math:`\\hat I_{a,k}` (kg m^2), >= 0.
    share : ndarray, shape (n,)
        :math:`s_k`, the share of the RMS residual it removes (0 where the joint does not accelerate).
    """

    armature: np.ndarray
    share: np.ndarray

    @property
    def motor_side(self) -> np.ndarray:
        """Per joint, whether the torque is motor-side (:data:`MOTOR_SIDE_SHARE`)."""
        return self.share >= MOTOR_SIDE_SHARE


def armature_evidence(model, log: Log, *, name: str = "log", residual=None) -> ArmatureEvidence | None:
    """The armature ``log``'s torque residual asks of ``model`` (module docstring); ``None`` if the log cannot tell.

    Parameters
    ----------
    model : ArmModel
        The arm, as loaded (its own armature, if any, is part of the residual).
    log : Log
        The run, with its measured torques.
    name : str
        The log's name in messages.
    residual : TorqueResidual, optional
        :func:`~rovo.logs.torque_residual.torque_residual` of ``model`` on ``log``, if already computed.
    """
    from rovo.logs.torque_residual import torque_residual

    found = residual
    if found is None:
        try:
            found = torque_residual(model, log, name=name)
        except ValueError:  # a log too short to filter (SmoothingError), or one that does not fit the model
            return None
    residual, accel = found.fit.measured - found.fit.predicted, found.acceleration
    power = np.sum(accel**2, axis=0)
    if not np.all(np.isfinite(residual)) or not np.any(power > 0):
        return None
    with np.errstate(invalid="ignore", divide="ignore"):
        fitted = np.where(power > 0, np.sum(residual * accel, axis=0) / power, 0.0)
        fitted = np.maximum(np.nan_to_num(fitted), 0.0)
        before = np.linalg.norm(residual, axis=0)
        after = np.linalg.norm(residual - fitted * accel, axis=0)
        share = np.where(before > 0, 1.0 - after / before, 0.0)
    return ArmatureEvidence(fitted, np.nan_to_num(share))
