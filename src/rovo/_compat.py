"""The old import paths of rovo's modules and names, kept working with a ``DeprecationWarning``.

rovo 0.2 laid its package out by layer (``rovo._util``, ``models``, ``logs``,
``observers``, ``control``, ``sim``, ``identification``, ``tuning``,
``analysis``, ``studies``, ``report``, ``cli``). An import of a module by its
old path (``rovo.readers``, ``rovo.experiments.tracking``) gives the module at
its new path (:data:`MOVED_MODULES`); a name that left a module that still
exists (``rovo.identification.synthesize_logs``) is found at its new place
(:data:`MOVED_NAMES`), and so is a renamed one: rovo 0.2 has one public class
per estimator, batched, whose ``stream(dt)`` is the streaming form
(``ReducedOrder`` is now ``ReducedOrderObserver``, and
``ReducedOrderObserver(model, K, dt)``, the old streaming class, gives
``ReducedOrderObserver(model, K).stream(dt)``). Each warns, naming the new
path, so that code can be moved on; nothing here is used by rovo itself.

The aliases are a meta-path finder installed by :func:`install` (``import
rovo`` calls it): it imports nothing until an old path is asked for.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import warnings

_THESIS = ("adaptive", "adaptive_noise", "chapter3", "force", "hardware_gains", "pd_step", "servo", "step_size", "tracking")
_BENCHMARK = ("arms", "artefacts", "conditions", "figures", "metrics", "motions", "protocol", "simulation", "tables")

#: Old module path -> new module path.
MOVED_MODULES = {
    **{f"rovo.{m}": f"rovo._util.{m}" for m in ("atomic", "strict_json", "progress", "interrupts", "table")},
    "rovo._checks": "rovo._util.checks",
    **{f"rovo.{m}": f"rovo.logs.{m}" for m in ("bags", "readers", "repair", "inspection", "timing", "encoder")},
    "rovo.logs_artefacts": "rovo.logs.artefacts",
    "rovo.identification.filtering": "rovo.logs.smoothing",
    "rovo.identification.residual": "rovo.logs.torque_residual",
    "rovo.analysis.noise_characterisation": "rovo.logs.noise",
    "rovo.analysis.noise_figures": "rovo.logs.noise_figures",
    "rovo.noise": "rovo.logs.sensor",
    "rovo.offline": "rovo.observers.whole_log",
    "rovo.reference": "rovo.observers.reference",
    **{f"rovo.{m}": f"rovo.sim.{m}" for m in ("trajectories", "environment", "metrics")},
    "rovo.plants": "rovo.sim",
    "rovo.plants.mujoco_plant": "rovo.sim.mujoco_plant",
    "rovo.identification.synthesize": "rovo.studies.excitation",
    "rovo.analysis.region": "rovo.studies.region",
    "rovo.runner": "rovo.studies.runner",
    "rovo.experiments": "rovo.studies",
    **{f"rovo.experiments.{m}": f"rovo.studies.thesis.{m}" for m in _THESIS},
    **{f"rovo.experiments.{m}": f"rovo.studies.{m}" for m in ("result", "tables", "figures", "methods", "estimators",
                                                             "fair_comparison", "urdf_validation")},
    "rovo.experiments.tunable": "rovo.studies.tuning_problems",
    "rovo.benchmark": "rovo.studies.benchmark",
    **{f"rovo.benchmark.{m}": f"rovo.studies.benchmark.{m}" for m in _BENCHMARK if m != "artefacts"},
    "rovo.benchmark.artefacts": "rovo.logs.artefacts",
    "rovo.render": "rovo.report",
    **{f"rovo.render.{m}": f"rovo.report.{m}" for m in ("document", "html", "markdown", "prose")},
}

_RENAMED_ESTIMATORS = {
    "rovo.observers.reduced_order": {"ReducedOrder": "ReducedOrderObserver"},
    "rovo.observers.disturbance": {"DisturbanceReducedOrder": "DisturbanceObserver"},
    "rovo.observers.ekf": {"ExtendedKalman": "ExtendedKalmanFilter",
                           "ExtendedKalmanDisturbance": "ExtendedKalmanDisturbanceFilter"},
    "rovo.observers.linear_servo": {"LinearFullOrder": "LinearFullOrderObserver",
                                    "LinearReducedOrder": "LinearReducedOrderObserver"},
    "rovo.observers.adaptive": {"AdaptiveReducedOrder": None},
    "rovo.observers.filtered_difference": {"FilteredDifferenceEstimator": None},
    "rovo.observers.backward_difference": {"BackwardDifferenceEstimator": None},
}
_OLD_ESTIMATOR_NAMES = {
    module: {old: f"{module}:{new}" if new else f"rovo._compat:{old}" for old, new in names.items()}
    for module, names in _RENAMED_ESTIMATORS.items()
}

#: Module -> {old name: module that now defines it, or ``"module:new name"``}, for names that left a module that
#: still exists or were renamed.
MOVED_NAMES = {
    **_OLD_ESTIMATOR_NAMES,
    "rovo.observers": {k: v for names in _OLD_ESTIMATOR_NAMES.values() for k, v in names.items()},
    "rovo": {k: _OLD_ESTIMATOR_NAMES[f"rovo.observers.{m}"][k] for m, k in (
        ("filtered_difference", "FilteredDifferenceEstimator"), ("backward_difference", "BackwardDifferenceEstimator"))},
    "rovo.identification": {name: "rovo.studies.excitation" for name in (
        "SumOfSines", "SyntheticLog", "excitation_trajectory", "synthesize_logs", "write_synthetic_logs")},
    "rovo.analysis": {"noise_characterisation": "rovo.logs.noise"},
    "rovo.analysis.stability_study": {"analyse": "rovo.studies.region", "with_empirical": "rovo.studies.region"},
    "rovo.logs": {name: "rovo.logs.csv" for name in ("read_table", "format_rows", "write_atomic", "prepare_directory")},
    "rovo.cli": {"main": "rovo.__main__"},
}


def _warn(old: str, new: str, stacklevel: int = 3) -> None:
    warnings.warn(f"{old} has moved to {new}; the old path will be removed", DeprecationWarning, stacklevel=stacklevel)


def moved_attribute(module: str, attr: str):
    """The value of the name ``attr`` that left ``module`` (:data:`MOVED_NAMES`), with a warning; ``AttributeError`` if none did."""
    target = MOVED_NAMES.get(module, {}).get(attr)
    if target is None:
        raise AttributeError(f"module {module!r} has no attribute {attr!r}")
    where, _, name = target.partition(":")
    value = getattr(importlib.import_module(where), name or attr)
    _warn(f"{module}.{attr}", getattr(value, "replacement", f"{where}.{name or attr}"), stacklevel=4)
    return value


def AdaptiveReducedOrder(adaptation, K, discretisation="auto", law="decorrelated", reference=None, a0=None):
    """rovo 0.1's batched adaptive observer: an :class:`~rovo.observers.AdaptiveObserver` of ``adaptation``'s model, Γ and box."""
    from rovo.observers import AdaptiveObserver

    return AdaptiveObserver(adaptation.model, K, adaptation.gamma, 0.0 if a0 is None else a0, discretisation, law,
                            adaptation.bounds, reference)


def FilteredDifferenceEstimator(model_or_n, K_f, dt: float):
    """rovo 0.1's streaming filtered difference: ``FilteredDifference(model_or_n, K_f).stream(dt)``."""
    from rovo.observers import FilteredDifference

    return FilteredDifference(model_or_n, K_f).stream(dt)


def BackwardDifferenceEstimator(model_or_n, dt: float):
    """rovo 0.1's streaming backward difference: ``BackwardDifference(model_or_n).stream(dt)``."""
    from rovo.observers import BackwardDifference

    return BackwardDifference(model_or_n).stream(dt)


AdaptiveReducedOrder.replacement = "rovo.observers.AdaptiveObserver(model, K, gamma, ...)"
FilteredDifferenceEstimator.replacement = "rovo.observers.FilteredDifference(n, K_f).stream(dt)"
BackwardDifferenceEstimator.replacement = "rovo.observers.BackwardDifference(n).stream(dt)"


class _Alias(importlib.abc.Loader):
    """Loads an old module path as the module at its new path."""

    def __init__(self, target: str):
        self.target = target

    def create_module(self, spec):
        _warn(spec.name, self.target)
        return importlib.import_module(self.target)

    def exec_module(self, module) -> None:
        """The module is the new one, already executed."""


class _WithMovedNames(importlib.abc.Loader):
    """Loads a module as usual, then answers for the names that left it."""

    def __init__(self, loader, moved: dict[str, str]):
        self.loader, self.moved = loader, moved

    def __getattr__(self, attr):  # get_source, get_filename, ...: the real loader's
        return getattr(self.loader, attr)

    def create_module(self, spec):
        return self.loader.create_module(spec)

    def exec_module(self, module) -> None:
        self.loader.exec_module(module)
        own = module.__dict__.get("__getattr__")
        moved, name = self.moved, module.__name__

        def __getattr__(attr):
            if attr in moved:
                return moved_attribute(name, attr)
            if own is not None:
                return own(attr)
            raise AttributeError(f"module {name!r} has no attribute {attr!r}")

        module.__getattr__ = __getattr__


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname, path, target=None):
        if fullname in MOVED_MODULES:
            return importlib.util.spec_from_loader(fullname, _Alias(MOVED_MODULES[fullname]))
        if fullname in MOVED_NAMES:
            spec = importlib.machinery.PathFinder.find_spec(fullname, path)
            if spec is not None and spec.loader is not None:
                spec.loader = _WithMovedNames(spec.loader, MOVED_NAMES[fullname])
            return spec
        return None


def install() -> None:
    """Put the finder of the old paths first on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder())
