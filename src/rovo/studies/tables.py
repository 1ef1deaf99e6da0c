"""Tables for the report: the default summary of an experiment, and the pieces experiments build their own from.

A :class:`Table` is plain text cells, so that the report (HTML, Markdown)
and the terminal render the same table. :func:`summary_table` is one row per
method with the experiment's key metrics, the thesis's value in a column
beside rovo's where the thesis prints one; an experiment whose results do
not fit that shape (a sweep, a comparison of gain sets) adds its own tables
to ``ExperimentResult.tables`` instead.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from rovo._util.table import Table

#: Column headings of the metrics, with their units.
METRIC_LABELS = {
    "pos_err_mean_deg": "mean |q − q_d| (deg)",
    "vel_err_mean_deg_s": "mean |q̇ − q̇_d| (deg/s)",
    "pos_err_max_deg": "max |q − q_d| (deg)",
    "vel_err_max_deg_s": "max |q̇ − q̇_d| (deg/s)",
    "torque_mean_nm": "mean |τ| (N m)",
    "chatter_nm": "chatter (N m)",
    "vel_est_rms_deg_s": "v̂ error, RMS after 1 s (deg/s)",
    "vel_est_rms_run_deg_s": "v̂ error, RMS over the run (deg/s)",
    "rise_time_s": "rise time (s)",
    "settling_time_s": "2 % settling (s)",
    "overshoot_deg": "overshoot (deg)",
    "a9_final_kg": "final â9 (kg)",
    "a9_min_kg": "min â9 (kg)",
    "a9_max_kg": "max â9 (kg)",
    "a9_bias_kg": "â9 bias (kg)",
    "H_hat_min_eig": "min eigenvalue of Ĥ (kg m²)",
    "diverged": "diverged",
    "pos_err_mean_mm": "mean position error (mm)",
    "vel_err_mean_mm_s": "mean velocity error (mm/s)",
    "force_err_mean_n": "mean force error (N)",
    "force_settle_time_s": "force settles (s)",
    "vel_est_rms_mm_s": "tool v̂ error, RMS (mm/s)",
    "vel_est_overshoot_deg_s": "v̂ error, overshoot (deg/s)",
    "vel_est_settling_time_s": "v̂ error, 2 % settling (s)",
    "vel_est_dev_continuous_deg_s": "v̂ error, off the continuous one (deg/s)",
    "objective": "objective",
    "feasible": "feasible",
}


def label(metric: str) -> str:
    """The column heading of ``metric`` (its name if it has none)."""
    return METRIC_LABELS.get(metric, metric)


def cell(values: Iterable[float] | None, digits: int = 3) -> str:
    """Per-joint values as one cell, ``"0.0159, 0.0151"``; "—" where undefined, "" for ``None``."""
    if values is None:
        return ""
    return ", ".join(f"{x:.{digits}g}" if np.isfinite(x) else "—" for x in np.atleast_1d(np.asarray(values, dtype=float)))


def summary_metrics(result) -> tuple[str, ...]:
    """The metrics of the summary table: ``result.summary``, else those the thesis prints, else all."""
    present = {metric for table in result.metrics.values() for metric in table}
    if result.summary:
        return tuple(m for m in result.summary if m in present)
    printed = {v.metric for v in result.thesis}
    ordered = list(dict.fromkeys(m for table in result.metrics.values() for m in table))
    return tuple(m for m in ordered if m in printed) or tuple(ordered)


def summary_table(result, metrics: Sequence[str] | None = None, title: str = "Summary") -> Table:
    """One row per method: the median over seeds of each of ``metrics`` (default :func:`summary_metrics`).

    A metric the thesis prints gets a "thesis" column beside it; the tables
    or sections it comes from are listed in the note. Medians are over the
    seeds where a metric is defined; a "diverged" column counts the seeds on
    which a method's loop diverged, where any did.
    """
    metrics = tuple(summary_metrics(result) if metrics is None else metrics)
    printed = {(v.method, v.metric): v for v in result.thesis}
    with_thesis = {metric for _, metric in printed}
    diverged = {method: result.diverged_seeds(method) for method in result.metrics}
    header = ["method"]
    for metric in metrics:
        header += [label(metric)] + (["thesis"] if metric in with_thesis else [])
    if any(diverged.values()):
        header.append("diverged")
    rows = []
    for method, table in result.metrics.items():
        row = [method]
        for metric in metrics:
            row.append(cell(result.finite_median(method, metric)) if metric in table else "")
            if metric in with_thesis:
                ref = printed.get((method, metric))
                row.append(cell(ref.values) if ref else "")
        if any(diverged.values()):
            row.append(f"{diverged[method]} of {len(table[next(iter(table))])} seeds" if diverged[method] else "")
        rows.append(tuple(row))
    sources = {}
    for value in result.thesis:
        sources.setdefault(value.method, []).append(value.source)
    note = "; ".join(f"{method}: {', '.join(dict.fromkeys(s))}" for method, s in sources.items())
    return Table(title, tuple(header), tuple(rows), f"Thesis values from {note}." if note else "")


def all_metrics_table(result) -> Table:
    """One row per method, one column per metric (median over the seeds where defined), headed by :func:`label`."""
    metrics = list(dict.fromkeys(m for table in result.metrics.values() for m in table))
    rows = tuple(
        (method, *(cell(result.finite_median(method, m)) if m in table else "" for m in metrics))
        for method, table in result.metrics.items()
    )
    return Table("All metrics", ("method", *map(label, metrics)), rows, "Medians over seeds, one value per joint; per-seed values in metrics.json.")


def tables_of(result) -> list[Table]:
    """The tables that summarise ``result``: its own (``result.tables``), else :func:`summary_table`."""
    return list(result.tables) if result.tables else [summary_table(result)]
