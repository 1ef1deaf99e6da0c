"""A run folder: metrics, traces, figures and a report (Markdown and self-contained HTML).

Layout written by :func:`write_run`::

    OUT/report.md, OUT/report.html, OUT/results.json
    OUT/<experiment>/metrics.json, <method>_trace.csv, <figure>.png

The folder is built under a hidden temporary name beside ``OUT`` and renamed
to ``OUT`` when complete (:func:`rovo.atomic.atomic_directory`), so ``OUT``
is either absent, the previous run, or this whole run.

The report is one structure (:mod:`rovo.render.document`) rendered twice,
so the Markdown and the HTML always say the same thing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import strict_json
from .atomic import atomic_directory, atomic_file, save_figure, write_text
from .experiments.result import ExperimentResult
from .render import document, html, markdown
from .render.document import RunTime


def _trace_csv(path: Path, trace, seed_index: int = 0) -> None:
    n = trace.q.shape[-1]
    cols = {"t": trace.t[:, None]}
    for key in ("q", "q_ref", "v", "v_ref", "v_hat", "q_meas", "tau"):
        arr = getattr(trace, key)
        cols[key] = arr if arr.ndim == 2 else arr[seed_index]
    header = ["t"] + [f"{k}{j + 1}" for k in list(cols)[1:] for j in range(n)]
    data = np.hstack(list(cols.values()))
    with atomic_file(path) as tmp:
        np.savetxt(tmp, data, delimiter=",", header=",".join(header), comments="", fmt="%.9g")


def _file_stem(method: str) -> str:
    """A method name as a file-name stem (``"published/sigma=0"`` -> ``"published_sigma-0"``)."""
    return method.replace("/", "_").replace("=", "-")


def write_experiment(result: ExperimentResult, folder: Path) -> list[tuple[str, str]]:
    """Write one experiment's metrics, traces and figures; returns ``(filename, caption)`` of the figures."""
    folder.mkdir(parents=True, exist_ok=True)
    payload = {"seeds": result.seeds, "per_seed": [result.to_json(i) for i in range(len(result.seeds))]}
    write_text(folder / "metrics.json", strict_json.dumps(payload, indent=1))
    for method, trace in result.traces.items():
        _trace_csv(folder / f"{_file_stem(method)}_trace.csv", trace)
    written = []
    for spec in result.figures:
        save_figure(spec.draw(result), folder / spec.filename, dpi=110)
        written.append((spec.filename, spec.caption))
    return written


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
