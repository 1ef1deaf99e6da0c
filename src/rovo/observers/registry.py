"""The registry of velocity estimators: name → :class:`EstimatorSpec`.

The offline estimator (:func:`rovo.observers.whole_log.estimate_velocities`), ``rovo
estimate --method``, the benchmark and the tuner list estimators from here
and nowhere else. Adding an estimator is one module with an
:class:`~rovo.observers.base.Estimator` subclass and one call of
:func:`register` — in :mod:`rovo.observers` for rovo's own, or in a user's
code::

    from rovo.observers import register
    register("my-filter", MyFilter, "what it does in one line")
"""

from __future__ import annotations

from dataclasses import dataclass

from rovo._util.checks import number_from_text
from rovo.observers.base import Estimator, Option, Parameter, joint_count
from rovo.observers.streaming import StreamingEstimator


@dataclass(frozen=True)
class EstimatorSpec:
    """One registered estimator.

    Attributes
    ----------
    name : str
        Registry name (``rovo estimate --method NAME``).
    functional : type
        The :class:`~rovo.observers.base.Estimator` subclass.
    summary : str
        One line for ``--list-methods``.
    """

    name: str
    functional: type
    summary: str

    @property
    def parameters(self) -> tuple[Parameter, ...]:
        """Tunable parameters (constructor keywords)."""
        return self.functional.parameters

    @property
    def options(self) -> tuple[Option, ...]:
        """Named choices (constructor keywords)."""
        return self.functional.options

    @property
    def needs_model(self) -> bool:
        return self.functional.needs_model

    @property
    def needs_torque(self) -> bool:
        return self.functional.needs_torque

    @property
    def estimates_disturbance(self) -> bool:
        return self.functional.estimates_disturbance

    @property
    def accepts_f_ext(self) -> bool:
        return self.functional.accepts_f_ext

    @property
    def accepts_v0(self) -> bool:
        """True if the estimator starts from an initial velocity ``v0`` (:attr:`Estimator.accepts_v0`)."""
        return self.functional.accepts_v0

    @property
    def parameter_estimate(self) -> str | None:
        """The field of its estimate holding the model's ``unknown`` parameters, or ``None``."""
        return self.functional.parameter_estimate

    def keywords(self) -> tuple[str, ...]:
        """Every keyword the estimator takes: its parameters, then its options."""
        return tuple(p.name for p in self.parameters) + tuple(o.name for o in self.options)

    def check_keywords(self, given: dict) -> dict:
        """``given`` without ``None`` values, checked: no unknown keyword, every required parameter present."""
        given = {k: v for k, v in given.items() if v is not None}
        for p in self.parameters:
            if p.required and p.name not in given:
                raise ValueError(f"method {self.name!r} needs {p.name} ({p.doc}{', ' + p.unit if p.unit else ''})")
        for key in given:
            if key not in self.keywords():
                raise ValueError(self._not_taken(key))
        return given

    def _not_taken(self, key: str) -> str:
        known = self.keywords()
        uses = f"it takes {', '.join(known)}" if known else "it has no parameters"
        return f"method {self.name!r} does not use {key} ({uses})"

    def parse(self, name: str, text: str, label: str | None = None):
        """The value of keyword ``name`` from command-line text: numbers ``"20,20"`` (one → a scalar) or an option's choice.

        ``label`` names the value in messages (a command-line option), default ``name``.
        """
        label = label or name
        for p in self.parameters:
            if p.name == name:
                try:
                    values = [number_from_text(x, label) for x in text.split(",")]
                except ValueError:
                    raise ValueError(f"{label} must be comma-separated numbers ({p.unit or 'no unit'}; finite, in ASCII "
                                     f"decimal or scientific notation), got {text!r}") from None
                return values[0] if len(values) == 1 else values
        for o in self.options:
            if o.name == name:
                if text not in o.choices:
                    raise ValueError(f"{label} must be one of {', '.join(o.choices)}, got {text!r}")
                return text
        raise ValueError(self._not_taken(name))

    def describe(self) -> list[str]:
        """One line per parameter and option: name, unit, default or range, what it is."""
        lines = []
        for p in self.parameters:
            default = "required" if p.required else f"default {p.default:g}"
            scope = "per joint" if p.per_joint else "an integer" if p.integer else "scalar or vector"
            search = f"tuned in [{p.low:g}, {p.high:g}]" if p.tuned else "not tuned (set from the log or known)"
            lines.append(f"{p.name} [{p.unit or '-'}], {scope}, {default}, {search}: {p.doc}")
        for o in self.options:
            lines.append(f"{o.name} = {' | '.join(o.choices)} (default {o.default}): {o.doc}")
        return lines

    def build(self, model=None, *, n_dof: int | None = None, **params) -> Estimator:
        """The estimator with ``params``, its keywords checked (:meth:`check_keywords`, then :meth:`create`)."""
        return self.create(model, n_dof, self.check_keywords(params))

    def create(self, model, n_dof: int | None, keywords: dict) -> Estimator:
        """The estimator with ``keywords`` that :meth:`check_keywords` returned (checked once, by the caller)."""
        if self.needs_model and model is None:
            raise ValueError(f"method {self.name!r} needs a model of the arm")
        n = joint_count(model if n_dof is None else n_dof)
        return self.functional.create(model, n, **keywords)

    def stream(self, model=None, *, dt: float, n_dof: int | None = None, **params) -> StreamingEstimator:
        """A ready streaming estimator at nominal period ``dt`` (s): :meth:`build`, then its :meth:`~rovo.observers.base.Estimator.stream`."""
        return self.build(model, n_dof=n_dof, **params).stream(dt)


REGISTRY: dict[str, EstimatorSpec] = {}


def register(name: str, functional: type, summary: str) -> EstimatorSpec:
    """Add an estimator to :data:`REGISTRY` (``ValueError`` if the name is taken or the class breaks the contract).

    ``functional`` is an :class:`~rovo.observers.base.Estimator` subclass,
    built from the registry's keywords by its
    :meth:`~rovo.observers.base.Estimator.create`.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"name must be a non-empty string, got {name!r}")
    if name in REGISTRY:
        raise ValueError(f"an estimator named {name!r} is already registered")
    if not (isinstance(functional, type) and issubclass(functional, Estimator)):
        raise ValueError(f"functional must be a subclass of rovo.observers.Estimator, got {functional!r}")
    spec = EstimatorSpec(name, functional, summary)
    REGISTRY[name] = spec
    return spec


def get(name: str) -> EstimatorSpec:
    """The spec of ``name``; ``ValueError`` listing the registered names otherwise."""
    if not isinstance(name, str) or name not in REGISTRY:
        raise ValueError(f"method must be one of {', '.join(REGISTRY)}; got {name!r}")
    return REGISTRY[name]


__all__ = ["REGISTRY", "EstimatorSpec", "get", "register"]
