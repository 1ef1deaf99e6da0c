"""rovo: reduced-order velocity observers for robot arms.

Estimate joint velocities from joint positions and torques with the
model-based observers of M. Erlic's thesis *Manipulator Control Using Reduced
Order Velocity Observers*, and use them for control.

>>> import rovo
>>> model = rovo.models.load("puma560-2dof")
>>> obs = rovo.ReducedOrderObserver(model, K=[20, 20]).stream(dt=0.004)

The submodules and names below are imported on first use (PEP 562), so that
``import rovo`` and the command line start without loading NumPy, SciPy or
Matplotlib.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from . import _compat

__version__ = "0.1.0"

#: Public name -> submodule that defines it.
_NAMES = {
    "AdaptiveObserver": "observers",
    "BackwardDifference": "observers",
    "FilteredDifference": "observers",
    "ReducedOrderObserver": "observers",
    "PositionSensor": "logs.sensor",
    "RK4Plant": "sim",
    "Trace": "sim",
    "simulate": "sim",
    "select_estimator": "tuning.truth_free",
    "load_selection": "tuning.selection_file",
    "estimate": "smoothers.offline",
    "read_log": "logs",
}
#: Public attribute -> the subpackage or module it is.
_SUBMODULES = {"control": "control", "logs": "logs", "models": "models", "observers": "observers", "sim": "sim",
               "metrics": "sim.metrics", "trajectories": "sim.trajectories"}

__all__ = sorted([*_NAMES, *_SUBMODULES])

_compat.install()


def __getattr__(name: str):
    """Import a public submodule or name of :mod:`rovo` when it is first used."""
    if name in _SUBMODULES:
        return importlib.import_module(f".{_SUBMODULES[name]}", __name__)
    if name in _NAMES:
        value = getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
        globals()[name] = value
        return value
    return _compat.moved_attribute(__name__, name)


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


if TYPE_CHECKING:  # the eager imports, for type checkers and editors
    from rovo import control, logs, models, observers, sim  # noqa: F401
    from rovo.sim import metrics, trajectories  # noqa: F401
    from rovo.logs.sensor import PositionSensor  # noqa: F401
    from rovo.observers import AdaptiveObserver, BackwardDifference, FilteredDifference, ReducedOrderObserver  # noqa: F401
    from rovo.sim import RK4Plant, Trace, simulate  # noqa: F401
    from rovo.tuning.truth_free import select_estimator  # noqa: F401
    from rovo.tuning.selection_file import load_selection  # noqa: F401
    from rovo.smoothers.offline import estimate  # noqa: F401
    from rovo.logs.csv import read_log  # noqa: F401
