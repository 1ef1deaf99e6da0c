"""The report of a run folder as one structure, which :mod:`rovo.report.html` and :mod:`rovo.report.markdown` render.

A :class:`Document` has a title, an introduction, one :class:`Section` per
experiment (its findings, summary tables, notes, figures and the table of
all its metrics) and, when the run was timed, a section with the seconds
each experiment took. Building it once keeps the HTML and the Markdown
saying the same thing.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from rovo.studies.tables import Table, all_metrics_table, summary_metrics, tables_of

TITLE = "rovo: reproduction of the thesis's studies"


@dataclass(frozen=True)
class Figure:
    path: str  # relative to the run folder
    caption: str


@dataclass(frozen=True)
class Section:
    anchor: str
    title: str
    meta: str  # one line: experiment name and seeds
    findings: tuple[str, ...] = ()
    tables: tuple[Table, ...] = ()
    notes: str = ""
    figures: tuple[Figure, ...] = ()
    details: Table | None = None  # the full table, collapsed in HTML


@dataclass(frozen=True)
class RunTime:
    """Wall time of a run, the processes it used, and the seconds of each experiment (run and written)."""

    wall_s: float
    jobs: int
    seconds: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Document:
    title: str
    intro: tuple[str, ...]
    sections: tuple[Section, ...]


def _seeds(seeds: Sequence[int]) -> str:
    seeds = list(seeds)
    if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"seeds {seeds[0]}–{seeds[-1]}"
    return ("seed " if len(seeds) == 1 else "seeds ") + ", ".join(map(str, seeds))


def experiment_section(result, figures: Sequence[tuple[str, str]]) -> Section:
    """The section of one experiment; ``figures`` are ``(file name, caption)`` in its folder."""
    return Section(
        anchor=result.name,
        title=result.title,
        meta=f"Experiment `{result.name}`, {_seeds(result.seeds)}" + ("; medians over the seeds." if len(result.seeds) > 1 else "."),
        findings=tuple(result.findings),
        tables=tuple(tables_of(result)),
        notes=result.notes.strip(),
        figures=tuple(Figure(f"{result.name}/{name}", caption) for name, caption in figures),
        details=all_metrics_table(result) if _summary_leaves_out_metrics(result) else None,
    )


def _summary_leaves_out_metrics(result) -> bool:
    """Whether the summary tables show less than every metric (then the section also gets the full table)."""
    every = {metric for table in result.metrics.values() for metric in table}
    return bool(every) and (bool(result.tables) or set(summary_metrics(result)) != every)


def time_section(run_time: RunTime, titles: Mapping[str, str]) -> Section:
    """The run's time per experiment, slowest first."""
    rows = tuple((name, titles.get(name, ""), f"{s:.1f}") for name, s in sorted(run_time.seconds.items(), key=lambda kv: -kv[1]))
    total = sum(run_time.seconds.values())
    table = Table("Seconds per experiment", ("experiment", "title", "seconds"), rows + (("total", "", f"{total:.1f}"),),
                  "Each experiment's time includes writing its traces and figures.")
    processes = "one process" if run_time.jobs == 1 else f"{run_time.jobs} processes"
    return Section("run-time", "Run time", f"Wall time {run_time.wall_s:.0f} s on {processes}.", tables=(table,))


def build(results: Sequence, figures: Mapping[str, Sequence[tuple[str, str]]], run_time: RunTime | None = None,
          quick: bool = False) -> Document:
    """The report of ``results`` (detached or not) with their written ``figures`` (by experiment name)."""
    intro = ["Each section is one study: what rovo finds, a summary beside the thesis's numbers where it prints "
             "them, the set-up and how it differs from the thesis, and the figures. Per-seed metrics are in each "
             "experiment's metrics.json, traces in its CSV files."]
    if quick:
        intro.append("Quick run (`--quick`): the slow studies ran on fewer seeds, fewer tuning trials or fewer "
                     "integration sub-steps (each section says which), so their numbers are a first look, not the "
                     "reproduction.")
    sections = [experiment_section(r, figures.get(r.name, ())) for r in results]
    if run_time is not None:
        sections.append(time_section(run_time, {r.name: r.title for r in results}))
    return Document(TITLE, tuple(intro), tuple(sections))
