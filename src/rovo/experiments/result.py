"""What an experiment returns: traces, metrics per method, and the thesis's values beside them."""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..sim import Trace


@dataclass(frozen=True)
class ThesisValue:
    """A number printed in the thesis: one value per joint of ``metric`` for ``method``."""

    method: str
    metric: str
    values: tuple[float, ...]
    source: str  # e.g. "Table 3.2"


@dataclass(frozen=True)
class FigureSpec:
    """A figure to draw from the result: ``draw(result) -> matplotlib Figure``."""

    filename: str
    caption: str
    draw: Callable


@dataclass(frozen=True)
class Table:
    """A table of an experiment's own layout (cells as text), shown in the report instead of the generic metric table."""

    title: str
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    note: str = ""


@dataclass
class ExperimentResult:
    """Outcome of one experiment over a batch of seeds.

    Attributes
    ----------
    name : str
        Registry name of the experiment.
    seeds : list of int
        Noise seeds; metric arrays have one row per seed.
    traces : dict
        Method name -> :class:`~rovo.sim.Trace` of the batch.
    metrics : dict
        Method name -> metric name -> array ``(B, n)`` (degrees, s, N m).
    thesis : list of ThesisValue
        The thesis's numbers for comparison.
    findings : list of str
        Sentences computed from the numbers (e.g. which loop settles faster).
    notes : str
        Set-up choices and known differences from the thesis (Markdown).
    figures : list of FigureSpec
    tables : list of Table
        Tables in the experiment's own layout; when there are any, the report
        shows them instead of one row per method and metric (every metric is
        still in ``metrics.json``).
    """

    name: str
    title: str
    seeds: list[int]
    traces: dict[str, Trace]
    metrics: dict[str, dict[str, np.ndarray]]
    thesis: list[ThesisValue] = field(default_factory=list)
    findings: list[str] = field(default_factory=list)
    notes: str = ""
    figures: Sequence[FigureSpec] = ()
    tables: list[Table] = field(default_factory=list)

    def median(self, method: str, metric: str) -> np.ndarray:
        """Median over seeds of one metric, per joint."""
        return np.median(self.metrics[method][metric], axis=0)

    def finite_median(self, method: str, metric: str) -> np.ndarray:
        """Median over the seeds where the metric is defined, per joint (NaN where it never is)."""
        values = self.metrics[method][metric]
        return np.array([np.median(c[np.isfinite(c)]) if np.isfinite(c).any() else np.nan for c in values.T])

    def to_json(self, seed_index: int = 0) -> dict:
        """``{"experiment", "seed", "methods": {METHOD: {METRIC: [per joint]}}}`` for one seed."""
        return {
            "experiment": self.name,
            "seed": self.seeds[seed_index],
            "methods": {
                method: {k: [_json_number(x) for x in v[seed_index]] for k, v in metrics.items()}
                for method, metrics in self.metrics.items()
            },
        }


def _json_number(x) -> float | None:
    """A float for JSON; ``None`` (null) where a metric is undefined (NaN, e.g. never settled)."""
    x = float(x)
    return x if np.isfinite(x) else None


def nan_where_diverged(compute: Callable) -> Callable:
    """Decorate ``compute(trace, ...) -> {metric: (B, k)}`` so that runs that diverged get NaN.

    Their records are meaningless, so the floating-point warnings their
    arithmetic raises are silenced too.
    """

    @functools.wraps(compute)
    def wrapper(trace: Trace, *args, **kwargs):
        with np.errstate(all="ignore"):
            table = compute(trace, *args, **kwargs)
        return {k: np.where(trace.diverged[:, None], np.nan, v) for k, v in table.items()}

    return wrapper
