"""Logs as robots write them: reading CSV files and ROS bags, measuring what they hold, repairing their artefacts.

:class:`Log` (timestamps, positions, torques) is what every estimator takes.
One idea per module: :mod:`~rovo.logs.log` (the log and its errors),
:mod:`~rovo.logs.csv` (CSV files), :mod:`~rovo.logs.bags` (ROS 1 and 2 bags),
:mod:`~rovo.logs.readers` (one entry point for both), :mod:`~rovo.logs.timing`
(tick grid, jitter, repeated and dropped samples), :mod:`~rovo.logs.encoder`
(encoder step and position noise), :mod:`~rovo.logs.inspection` (all of it for
one log: ``rovo inspect``), :mod:`~rovo.logs.repair` (``--repair``),
:mod:`~rovo.logs.artefacts` (what a real logger does to a clean log),
:mod:`~rovo.logs.smoothing` (the zero-phase filter of identification and of
the torque residual), :mod:`~rovo.logs.torque_residual` (how well a model
explains a log's torque), :mod:`~rovo.logs.noise` and
:mod:`~rovo.logs.noise_figures` (the noise characterisation of Appendix A).

The names below are imported on first use, so that ``import rovo.logs``
loads neither SciPy nor ``rosbags``.
"""

from __future__ import annotations

import importlib

from .csv import read_log, read_velocities, write_log, write_velocities
from .log import MIN_INTERVAL, Log, LogError, LogWarning

#: Public name -> module of this package that defines it, imported on first use.
_LAZY = {
    "read_any": "readers", "footprint": "readers", "log_joint_names": "readers",
    "repair_log": "repair", "Repair": "repair", "inspect_log": "inspection", "Inspection": "inspection",
    "add_logging_artefacts": "artefacts", "tick_grid": "timing", "position_noise": "encoder",
    "torque_residual": "torque_residual",
}

__all__ = ["MIN_INTERVAL", "Inspection", "Log", "LogError", "LogWarning", "Repair", "add_logging_artefacts", "footprint",
           "inspect_log", "log_joint_names", "position_noise", "read_any", "read_log", "read_velocities", "repair_log",
           "tick_grid", "torque_residual", "write_log", "write_velocities"]


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
