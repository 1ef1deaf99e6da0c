r"""Contact environments for the simulator (thesis 5.4.2, SPEC 4).

An environment maps the tool pose to the force the tool exerts on it,
:math:`F_{ext}`, which enters the arm's dynamics as :math:`-J^T(q)F_{ext}`
(2.8) and is read by an ideal force sensor. A wall pushes along its normal
only: besides ``force(pose)`` (the sensor's reading) it gives the normal
pose coordinate ``axis`` and ``normal_force(pose)``, from which
:func:`contact_torque` takes one row of :math:`J`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo._util.checks import positive_scalar


@dataclass(frozen=True)
class Wall:
    r"""A frictionless stiff wall normal to one Cartesian axis.

    :math:`F_{ext} = k\,(x_a - x_w)\,e_a` while :math:`x_a > x_w`, else 0
    (a spring that only pushes). Defaults: the wall of 5.4.2,
    :math:`x_w = 0.65` m, :math:`k = 10^4` N/m, along :math:`x`.

    Parameters
    ----------
    position : float
        Wall location along ``axis`` (m).
    stiffness : float
        Contact stiffness (N/m), > 0.
    axis : int
        Index of the pose coordinate normal to the wall.
    """

    position: float = 0.65
    stiffness: float = 1.0e4
    axis: int = 0

    def __post_init__(self):
        positive_scalar(self.stiffness, "stiffness")
        if not np.isfinite(self.position):
            raise ValueError(f"position must be finite, got {self.position!r}")

    def normal_force(self, pose: np.ndarray) -> np.ndarray:
        r"""The force's one non-zero coordinate, :math:`k\,\max(x_a - x_w, 0)` (N), shape ``pose.shape[:-1]``."""
        return self.stiffness * np.maximum(np.asarray(pose, dtype=float)[..., self.axis] - self.position, 0.0)

    def force(self, pose: np.ndarray) -> np.ndarray:
        """Force on the wall (N, and N m for rotational coordinates), shaped like ``pose``."""
        pose = np.asarray(pose, dtype=float)
        out = np.zeros(pose.shape)
        out[..., self.axis] = self.normal_force(pose)
        return out


def contact_torque(model, environment, q: np.ndarray) -> np.ndarray:
    r"""Joint torque :math:`J^T(q)F_{ext}` of the contact at configuration ``q``.

    :math:`F_{ext} = f_n e_a` has only the normal coordinate ``a =
    environment.axis`` non-zero, so :math:`J^TF_{ext} = f_n J_{a,:}^T`, one
    row of :math:`J`; in free motion (no force in the batch) :math:`J` is
    not evaluated.
    """
    f_n = environment.normal_force(model.forward_kinematics(q))
    if not np.count_nonzero(f_n):
        return np.zeros(np.shape(q))
    return model.jacobian(q)[..., environment.axis, :] * f_n[..., None]
