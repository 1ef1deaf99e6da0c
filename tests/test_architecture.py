"""The package's structure: its layers import only below them, no import cycles, estimators in one place, small units.

Every module under ``src/rovo`` is parsed with :mod:`ast` (not imported), and
every ``import`` statement counts, also those inside functions and under
``TYPE_CHECKING``: a lazy import hides a cycle from Python at import time,
not from the design.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
ROOT = "rovo"
ESTIMATOR_BASES = {"Estimator", "ModelBasedEstimator", "ModelFreeEstimator"}


def _modules() -> dict[str, tuple[Path, bool]]:
    """Dotted name -> (file, is a package ``__init__``) of every module of rovo."""
    out = {}
    for path in sorted((SRC / ROOT).rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        package = parts[-1] == "__init__"
        out[".".join(parts[:-1] if package else parts)] = (path, package)
    return out


MODULES = _modules()
TREES = {name: ast.parse(path.read_text(), filename=str(path)) for name, (path, _) in MODULES.items()}


def _imported(name: str, tree: ast.Module) -> set[str]:
    """The rovo modules that module ``name`` imports (a ``from X import y`` counts as ``X.y`` when that is a module)."""
    package = name if MODULES[name][1] else name.rpartition(".")[0]
    targets: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                targets.add(sub if sub in MODULES else source)
    return {t for t in targets if t in MODULES and t != name}


GRAPH = {name: _imported(name, tree) for name, tree in TREES.items()}


def _unit(name: str) -> str:
    """The part of rovo a module belongs to: its subpackage (``rovo.models``) or itself (``rovo.__main__``)."""
    return ".".join(name.split(".")[:2])


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of nodes (first = last), or ``None``."""
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    path: list[str] = []

    def visit(node):
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        state[node] = 2
        path.pop()
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_the_parser_sees_every_kind_of_import():
    # relative, absolute, inside a function: one of each is known to be in the package
    assert "rovo.identification.selection" in GRAPH["rovo.identification.recursive"]
    assert "rovo.models.urdf.model" in GRAPH["rovo.models.urdf.loading"]
    assert "rovo.models.urdf" in GRAPH["rovo.models.catalogue"]  # the lazy import of from_urdf
    assert len(MODULES) > 80


def test_cycle_finder_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_no_cycle_between_modules():
    cycle = _cycle(GRAPH)
    assert cycle is None, "modules import each other: " + " -> ".join(cycle)


def _units() -> dict[str, set[str]]:
    units: dict[str, set[str]] = {}
    for name, targets in GRAPH.items():
        units.setdefault(_unit(name), set()).update(_unit(t) for t in targets if _unit(t) != _unit(name))
    return units


def test_no_cycle_between_packages():
    cycle = _cycle(_units())
    assert cycle is None, "parts of rovo import each other: " + " -> ".join(cycle)


#: The layers of rovo, bottom to top: a module imports only from its own package and from the layers below its own.
#: Packages of one tier do not import each other.
LAYERS = (("_util",), ("_compiled",), ("models",), ("logs",), ("datasets",), ("observers",), ("smoothers",), ("control",), ("sim",),
          ("identification", "tuning", "analysis"), ("studies",), ("report",), ("cli",))
RANK = {package: rank for rank, tier in enumerate(LAYERS) for package in tier}
#: The package's face, above every layer: ``import rovo``'s lazy names, the entry point, the old import paths.
FACE = {"rovo", "rovo.__main__", "rovo._compat"}


def _layer(name: str) -> str | None:
    parts = name.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in RANK else None


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """``"importer (layer) -> imported (layer)"`` for every import that does not point below the importer's layer."""
    found = []
    for name, targets in sorted(graph.items()):
        if name in FACE:
            continue
        own = _layer(name)
        assert own is not None, f"{name} belongs to no layer: put it in one of {sorted(RANK)}"
        for target in sorted(targets):
            other = _layer(target)
            if other is None and target in FACE - {"rovo"}:  # the root itself (its __version__) is every import's parent
                found.append(f"{name} ({own}) -> {target} (the package's face)")
            elif other is not None and other != own and RANK[other] >= RANK[own]:
                found.append(f"{name} ({own}) -> {target} ({other})")
    return found


def test_every_module_is_in_a_layer_or_the_face():
    assert all(name in FACE or _layer(name) for name in MODULES), sorted(n for n in MODULES if n not in FACE and not _layer(n))


def test_layers_import_only_below():
    assert upward_imports(GRAPH) == []


def test_the_layer_check_fails_on_a_planted_upward_import():
    """A model that imports a study, a log reader that imports the tuner, two packages of one tier: all found."""
    planted = {**GRAPH, "rovo.models.base": GRAPH["rovo.models.base"] | {"rovo.studies.study"},
               "rovo.logs.csv": GRAPH["rovo.logs.csv"] | {"rovo.tuning.truth_free"},
               "rovo.analysis.bounds": GRAPH["rovo.analysis.bounds"] | {"rovo.identification.batch"}}
    assert upward_imports(planted) == ["rovo.analysis.bounds (analysis) -> rovo.identification.batch (identification)",
                                       "rovo.logs.csv (logs) -> rovo.tuning.truth_free (tuning)",
                                       "rovo.models.base (models) -> rovo.studies.study (studies)"]


def test_the_package_has_few_loose_modules():
    loose = sorted(p.name for p in (SRC / ROOT).glob("*.py"))
    assert len(loose) <= 4, loose


def _estimator_classes(tree: ast.Module) -> list[str]:
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef):
            bases = {b.id if isinstance(b, ast.Name) else b.attr if isinstance(b, ast.Attribute) else None
                     for b in node.bases}
            if bases & ESTIMATOR_BASES:
                names.append(node.name)
    return names


def test_estimators_are_defined_only_in_observers():
    outside = {name: _estimator_classes(tree) for name, tree in TREES.items() if _unit(name) != "rovo.observers"}
    assert not {k: v for k, v in outside.items() if v}
    assert "ReducedOrderObserver" in _estimator_classes(TREES["rovo.observers.reduced_order"])  # the check sees them


@pytest.mark.parametrize("source, expected", [
    ("from ..observers.base import Estimator\nclass Mine(Estimator): pass", ["Mine"]),
    ("import rovo.observers.base as b\nclass Mine(b.ModelBasedEstimator): pass", ["Mine"]),
    ("class Plain(object): pass", []),
])
def test_estimator_check_recognises_subclasses(source, expected):
    assert _estimator_classes(ast.parse(source)) == expected
