"""What an experiment returns: traces, metrics per method, and the thesis's values beside them."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from rovo.sim import Trace
from rovo._util.strict_json import finite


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
    summary : tuple of str
        Metrics of the report's summary table (default: those the thesis
        prints, else all; :func:`rovo.studies.tables.summary_table`).
    tables : list of Table
        Tables that replace the summary table in the report, for results
        that are not one row per method (a sweep, gain sets).
    diverged : dict or None
        Method name -> number of seeds on which its loop diverged, kept by
        :meth:`detached` (otherwise read from ``traces``).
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
    summary: tuple[str, ...] = ()
    tables: list = field(default_factory=list)
    diverged: dict[str, int] | None = None

    def diverged_seeds(self, method: str) -> int:
        """On how many seeds the loop of ``method`` diverged (0 for a method without a trace)."""
        trace = self.traces.get(method)
        if trace is not None:
            return int(np.sum(trace.diverged))
        return (self.diverged or {}).get(method, 0)

    def detached(self) -> ExperimentResult:
        """A copy without the traces and the figure functions: small and picklable, enough for a report.

        Call it after the figures are drawn (:func:`rovo.studies.output.write_experiment`).
        """
        counts = {method: self.diverged_seeds(method) for method in self.metrics}
        return dataclasses.replace(self, traces={}, figures=(), diverged=counts)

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
                # null where a metric is undefined (NaN, e.g. never settled)
                method: {k: finite(np.asarray(v[seed_index], dtype=float)) for k, v in metrics.items()}
                for method, metrics in self.metrics.items()
            },
        }

    def median_json(self) -> dict:
        """``{"experiment", "seeds", "methods": {METHOD: {METRIC: [per joint]}}}``, medians over the seeds where defined."""
        return {
            "experiment": self.name,
            "seeds": list(self.seeds),
            "methods": {
                method: {k: finite(self.finite_median(method, k)) for k in metrics}
                for method, metrics in self.metrics.items()
            },
        }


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
