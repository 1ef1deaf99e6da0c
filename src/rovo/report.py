"""A run folder: metrics, traces, figures and a report (Markdown and self-contained HTML).

Layout written by :func:`write_run`::

    OUT/report.md, OUT/report.html, OUT/results.json
    OUT/<experiment>/metrics.json, <method>_trace.csv, <figure>.png

The report is one structure rendered twice, so the Markdown and the HTML
always say the same thing.
"""

from __future__ import annotations

import base64
import html
import json
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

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
    np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt="%.9g")


def _file_stem(method: str) -> str:
    """A method name as a file-name stem (``"published/sigma=0"`` -> ``"published_sigma-0"``)."""
    return method.replace("/", "_").replace("=", "-")


def write_experiment(result: ExperimentResult, folder: Path) -> list[tuple[str, str]]:
    """Write one experiment's metrics, traces and figures; returns ``(filename, caption)`` of the figures."""
    folder.mkdir(parents=True, exist_ok=True)
    payload = {"seeds": result.seeds, "per_seed": [result.to_json(i) for i in range(len(result.seeds))]}
    (folder / "metrics.json").write_text(json.dumps(payload, indent=1))
    for method, trace in result.traces.items():
        _trace_csv(folder / f"{_file_stem(method)}_trace.csv", trace)
    written = []
    for spec in result.figures:
        fig = spec.draw(result)
        fig.savefig(folder / spec.filename, dpi=110)
        plt.close(fig)
        written.append((spec.filename, spec.caption))
    return written


def _tables(res: ExperimentResult) -> list[tuple[str, list[str], list[list[str]], str]]:
    """``(title, header, body, note)`` of every table of a result: its own tables, else the generic one."""
    if res.tables:
        return [(t.title, list(t.header), [list(r) for r in t.rows], t.note) for t in res.tables]
    header, body = table_cells(res)
    return [("", header, body, "")]


def _markdown(results, figures) -> str:
    out = ["# rovo: reproduction of the thesis's studies", ""]
    for res in results:
        out += [f"## {res.title}", "", f"Experiment `{res.name}`, seeds {res.seeds} (medians over seeds).", ""]
        out += [f"- {f}" for f in res.findings] + [""]
        for title, header, body, note in _tables(res):
            out += [f"### {title}", ""] if title else []
            out += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            out += ["| " + " | ".join(row) + " |" for row in body]
            out += ["", note, ""] if note else [""]
        out += [res.notes.strip(), ""]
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
        parts.append(f"<h2>{html.escape(res.title)}</h2><p>Experiment <code>{res.name}</code>, seeds {res.seeds} (medians over seeds).</p>")
        parts.append("<ul>" + "".join(f"<li>{html.escape(f)}</li>" for f in res.findings) + "</ul>")
        for title, header, body, note in _tables(res):
            if title:
                parts.append(f"<h3>{html.escape(title)}</h3>")
            parts.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>")
            parts += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in body]
            parts.append("</table>" + (f"<p>{html.escape(note)}</p>" if note else ""))
        parts.append(f"<pre>{html.escape(res.notes.strip())}</pre>")
        for fn, cap in figures[res.name]:
            data = base64.b64encode((out_dir / res.name / fn).read_bytes()).decode()
            parts.append(f"<figure><img src='data:image/png;base64,{data}' alt='{html.escape(cap)}'><figcaption>{html.escape(cap)}</figcaption></figure>")
    parts.append("</body></html>")
    return "\n".join(parts)


def write_run(results: list[ExperimentResult], out_dir: Path) -> Path:
    """Write every experiment and the combined report into ``out_dir``; returns the HTML report's path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    figures = {res.name: write_experiment(res, out_dir / res.name) for res in results}
    (out_dir / "results.json").write_text(json.dumps([r.to_json() for r in results], indent=1))
    (out_dir / "report.md").write_text(_markdown(results, figures))
    report = out_dir / "report.html"
    report.write_text(_html(results, figures, out_dir))
    return report
