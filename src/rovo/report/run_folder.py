"""A run folder: metrics, traces, figures and a report (Markdown and self-contained HTML).

Layout written by :func:`write_run`::

    OUT/report.md, OUT/report.html, OUT/results.json
    OUT/<experiment>/metrics.json, <method>_trace.csv, <figure>.png

The folder is built under a hidden temporary name beside ``OUT`` and renamed
to ``OUT`` when complete (:func:`rovo._util.atomic.atomic_directory`), so ``OUT``
is either absent, the previous run, or this whole run.

The report is one structure (:mod:`rovo.report.document`) rendered twice,
so the Markdown and the HTML always say the same thing.
"""

from __future__ import annotations

from pathlib import Path

from rovo._util import strict_json
from rovo._util.atomic import atomic_directory, write_text
from rovo.studies.output import write_experiment
from rovo.studies.result import ExperimentResult
from rovo.report import document, html, markdown
from rovo.report.document import RunTime


def write_report(results: list[ExperimentResult], figures: dict[str, list[tuple[str, str]]], out_dir: Path,
                 run_time: RunTime | None = None, quick: bool = False) -> Path:
    """Write ``results.json``, ``report.md`` and ``report.html`` into ``out_dir``; returns the HTML report's path.

    ``figures`` maps each experiment to the ``(filename, caption)`` list
    :func:`write_experiment` returned; ``results`` may be detached.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    doc = document.build(results, figures, run_time, quick)
    write_text(out_dir / "results.json", strict_json.dumps([r.to_json() for r in results], indent=1))
    write_text(out_dir / "report.md", markdown.render(doc))
    report = out_dir / "report.html"
    write_text(report, html.render(doc, out_dir))
    return report


def write_run(results: list[ExperimentResult], out_dir: Path) -> Path:
    """Write every experiment and the combined report into ``out_dir``; returns the HTML report's path."""
    out_dir = Path(out_dir)
    with atomic_directory(out_dir) as build:
        figures = {res.name: write_experiment(res, build / res.name) for res in results}
        write_report(results, figures, build)
    return out_dir / "report.html"
