"""The thesis's studies as named, runnable experiments.

Each module has ``NAME``, ``TITLE`` and ``run(seeds, *, quick=False,
progress=silent) -> ExperimentResult``; ``REGISTRY`` maps names to modules
in the order ``rovo run all`` reports them.

``quick=True`` makes the slow studies smaller for a first look (each says
how in its ``run``; the studies that take seconds ignore it), and
``progress(fraction, detail)`` is told how far the study has got
(:mod:`rovo.progress`). Slow studies also give ``EXPECTED_S``, their rough
run time, so that :mod:`rovo.runner` starts them first. A study with
``IN_ALL = False`` (the estimator benchmark, which alone takes longer than
the main job's budget) runs only by its name; ``ALL`` lists the others, what
``rovo run all`` runs.
"""

from __future__ import annotations

from . import adaptive, adaptive_noise, force, hardware_gains, pd_step, servo, step_size, tracking
from . import estimators, fair_comparison, urdf_validation
from .result import ExperimentResult, FigureSpec, ThesisValue

REGISTRY = {m.NAME: m for m in (pd_step, tracking, step_size, hardware_gains, adaptive, adaptive_noise, servo, force, urdf_validation, fair_comparison, estimators)}
#: What ``rovo run all`` runs, in report order.
ALL = tuple(name for name, module in REGISTRY.items() if getattr(module, "IN_ALL", True))


def get(name: str):
    """The experiment module registered as ``name`` (``ValueError`` listing the names otherwise)."""
    if name not in REGISTRY:
        raise ValueError(f"experiment must be one of {list(REGISTRY)} or 'all', got {name!r}")
    return REGISTRY[name]


__all__ = ["ALL", "REGISTRY", "ExperimentResult", "FigureSpec", "ThesisValue", "get"]
