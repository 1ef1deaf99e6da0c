"""A run folder: metrics, traces, figures and a report (Markdown and self-contained HTML).

Layout written by :func:`write_run`::

    OUT/report.md, OUT/report.html, OUT/results.json, OUT/.rovo-complete
    OUT/<experiment>/metrics.json, <method>_trace.csv, <figure>.png

The folder is built under a hidden temporary name beside ``OUT`` and renamed
to ``OUT`` when complete (:func:`rovo.atomic.atomic_directory`), so ``OUT``
is either absent, the previous run, or this whole run.

The report is one structure rendered twice, so the Markdown and the HTML
always say the same thing.
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import strict_json
from .atomic import atomic_directory, atomic_file, save_figure, write_text
from .experiments.result import ExperimentResult


@dataclass(frozen=True)
class Row:
    """One line of a comparison table: our median per joint beside the thesis's value."""

    method: str
    metric: str
    ours: tuple[float, ...]
    thesis: tuple[float, ...] | None
    source: str


def comparison_rows(result: ExperimentResult) -> list[Row]:
    """Every metric of every method (median over seeds), with the thesis's value where it prints one."""
    printed = {(v.method, v.metric): v for v in result.thesis}
    rows = []
    for method, table in result.metrics.items():
        for metric in table:
            ref = printed.get((method, metric))
            rows.append(
                Row(method, metric, tuple(result.median(method, metric).tolist()),
                    ref.values if ref else None, ref.source if ref else "")
            )
    return rows


def _fmt(values) -> str:
    return ", ".join(f"{x:.4g}" if np.isfinite(x) else "—" for x in values)


def table_cells(result: ExperimentResult) -> tuple[list[str], list[list[str]]]:
    """Header and body cells of an experiment's comparison table (joints joined in one cell)."""
    header = ["method", "metric", "rovo", "thesis", "source"]
    body = [
        [r.method, r.metric, _fmt(r.ours), _fmt(r.thesis) if r.thesis else "", r.source]
        for r in comparison_rows(result)
    ]
    return header, body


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


def _markdown(results, figures) -> str:
    out = ["# rovo: reproduction of the thesis's studies", ""]
    for res in results:
        header, body = table_cells(res)
        out += [f"## {res.title}", "", f"Experiment `{res.name}`, seeds {res.seeds} (medians over seeds).", ""]
        out += [f"- {f}" for f in res.findings] + [""]
        out += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        out += ["| " + " | ".join(row) + " |" for row in body]
        out += ["", res.notes.strip(), ""]
        out += [f"![{cap}]({res.name}/{fn})\n\n*{cap}*\n" for fn, cap in figures[res.name]]
    return "\n".join(out)


def _html(results, figures, out_dir: Path) -> str:
    style = (
        "body{font-family:sans-serif;max-width:60em;margin:auto;padding:1em}"
        "table{border-collapse:collapse;font-size:0.85em}td,th{border:1px solid #bbb;padding:2px 6px}"
        "img{max-width:100%}pre{white-space:pre-wrap}"
    )
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>rovo report</title><style>{style}</style></head><body>",
             "<h1>rovo: reproduction of the thesis's studies</h1>"]
    for res in results:
        header, body = table_cells(res)
        parts.append(f"<h2>{html.escape(res.title)}</h2><p>Experiment <code>{res.name}</code>, seeds {res.seeds} (medians over seeds).</p>")
        parts.append("<ul>" + "".join(f"<li>{html.escape(f)}</li>" for f in res.findings) + "</ul>")
        parts.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>")
        parts += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in body]
        parts.append(f"</table><pre>{html.escape(res.notes.strip())}</pre>")
        for fn, cap in figures[res.name]:
            data = base64.b64encode((out_dir / res.name / fn).read_bytes()).decode()
            parts.append(f"<figure><img src='data:image/png;base64,{data}' alt='{html.escape(cap)}'><figcaption>{html.escape(cap)}</figcaption></figure>")
    parts.append("</body></html>")
    return "\n".join(parts)


def write_run(results: list[ExperimentResult], out_dir: Path) -> Path:
    """Write every experiment and the combined report as the folder ``out_dir``; returns the HTML report's path.

    The folder appears complete or not at all (module docstring); an existing
    ``out_dir`` is replaced only if it is empty or a run folder written this
    way, else :class:`rovo.atomic.OutputError` is raised.
    """
    out_dir = Path(out_dir)
    with atomic_directory(out_dir) as build:
        figures = {res.name: write_experiment(res, build / res.name) for res in results}
        write_text(build / "results.json", strict_json.dumps([r.to_json() for r in results], indent=1))
        write_text(build / "report.md", _markdown(results, figures))
        write_text(build / "report.html", _html(results, figures, build))
    return out_dir / "report.html"
