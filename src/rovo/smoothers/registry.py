"""The registry of smoothers: name → :class:`SmootherSpec` (``rovo estimate --offline --method NAME``).

A spec is an :class:`~rovo.observers.registry.EstimatorSpec` whose class is a
:class:`~rovo.smoothers.base.Smoother`: the same keywords, parsing of
command-line values, descriptions and checks. Adding a smoother is one
module with a :class:`~rovo.smoothers.base.Smoother` subclass and one call of
:func:`register`.
"""

from __future__ import annotations

from dataclasses import dataclass

from rovo.observers.registry import EstimatorSpec
from rovo.smoothers.base import Smoother


@dataclass(frozen=True)
class SmootherSpec(EstimatorSpec):
    """One registered smoother (attributes as :class:`~rovo.observers.registry.EstimatorSpec`; ``functional`` is the smoother's class)."""

    @property
    def linear(self) -> bool:
        """True if the smoother is linear in each joint's positions."""
        return self.functional.linear

    def stream(self, *args, **kwargs):
        """A smoother has no streaming form: it needs the whole log."""
        raise ValueError(f"{self.name!r} is a smoother: it needs the whole log, and has no streaming form")


SMOOTHERS: dict[str, SmootherSpec] = {}


def register(name: str, functional: type, summary: str) -> SmootherSpec:
    """Add a smoother to :data:`SMOOTHERS` (``ValueError`` if the name is taken or the class is not a :class:`Smoother`)."""
    problem = next((message for bad, message in (
        (not isinstance(name, str) or not name, f"name must be a non-empty string, got {name!r}"),
        (name in SMOOTHERS, f"a smoother named {name!r} is already registered"),
        (not (isinstance(functional, type) and issubclass(functional, Smoother)),
         f"functional must be a subclass of rovo.smoothers.Smoother, got {functional!r}"),
    ) if bad), None)
    if problem:
        raise ValueError(problem)
    SMOOTHERS[name] = SmootherSpec(name, functional, summary)
    return SMOOTHERS[name]


def get(name: str) -> SmootherSpec:
    """The spec of ``name``; ``ValueError`` listing the registered smoothers otherwise."""
    if not isinstance(name, str) or name not in SMOOTHERS:
        raise ValueError(f"an offline method must be auto or one of {', '.join(SMOOTHERS)}; got {name!r}")
    return SMOOTHERS[name]


__all__ = ["SMOOTHERS", "SmootherSpec", "get", "register"]
