"""Closed-loop simulation: the sampled loop, its plants, sensors, trajectories, contact environments and metrics.

:func:`simulate` runs controller and estimator on a plant: rovo's own
:class:`RK4Plant` (:mod:`~rovo.sim.rk4_plant`), or :class:`MujocoPlant`
(:mod:`~rovo.sim.mujoco_plant`, the ``mujoco`` extra) for an independent
check. :mod:`~rovo.logs.sensor` (noise, quantisation),
:mod:`~rovo.sim.trajectories`, :mod:`~rovo.sim.environment` (the wall of
5.4.2) and :mod:`~rovo.sim.metrics` (the thesis's table metrics) complete it.
"""

from __future__ import annotations

from .loop import Trace, simulate
from .rk4_plant import RK4Plant
from ..logs.sensor import PositionSensor

__all__ = ["MujocoPlant", "PositionSensor", "RK4Plant", "Trace", "simulate"]


def __getattr__(name: str):
    if name == "MujocoPlant":  # imports MuJoCo: on first use only
        from .mujoco_plant import MujocoPlant

        return MujocoPlant
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
