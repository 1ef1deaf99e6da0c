"""Plants for :func:`rovo.simulate` besides rovo's own RK4 integration of the model.

:class:`MujocoPlant` (the ``mujoco`` extra) integrates a URDF arm with MuJoCo's
physics, an implementation independent of the Pinocchio model rovo's
estimators and controllers use.
"""

from __future__ import annotations

__all__ = ["MujocoPlant"]


def __getattr__(name):
    if name == "MujocoPlant":
        from .mujoco_plant import MujocoPlant

        return MujocoPlant
    raise AttributeError(name)
