"""The thesis's studies as named, runnable experiments.

Each module has ``NAME``, ``TITLE`` and ``run(seeds) -> ExperimentResult``;
``REGISTRY`` maps names to modules in the order ``rovo run all`` runs them.
"""

from __future__ import annotations

from . import adaptive, adaptive_noise, force, hardware_gains, pd_step, servo, step_size, tracking
from . import estimators, fair_comparison, urdf_validation
from .result import ExperimentResult, FigureSpec, ThesisValue

REGISTRY = {m.NAME: m for m in (pd_step, tracking, step_size, hardware_gains, adaptive, adaptive_noise, servo, force, urdf_validation, fair_comparison, estimators)}


def get(name: str):
    """The experiment module registered as ``name`` (``ValueError`` listing the names otherwise)."""
    if name not in REGISTRY:
        raise ValueError(f"experiment must be one of {list(REGISTRY)} or 'all', got {name!r}")
    return REGISTRY[name]


__all__ = ["REGISTRY", "ExperimentResult", "FigureSpec", "ThesisValue", "get"]
