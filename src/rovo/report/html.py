"""A :class:`~rovo.report.document.Document` as one self-contained HTML page (figures embedded as data URIs)."""

from __future__ import annotations

import base64
import html
from pathlib import Path

from rovo.studies.tables import Table
from rovo.report import prose
from rovo.report.document import Document, Section

STYLE = (
    "body{font-family:system-ui,sans-serif;max-width:62em;margin:auto;padding:1em 1.5em;line-height:1.45;color:#222}"
    "h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2.2em}"
    "table{border-collapse:collapse;font-size:.85em;margin:.6em 0}caption{text-align:left;font-weight:bold;padding:.3em 0}"
    "td,th{border:1px solid #bbb;padding:2px 7px;vertical-align:top}th{background:#f0f0f0}"
    "td:not(:first-child){font-variant-numeric:tabular-nums}"
    ".note{font-size:.85em;color:#555;margin-top:0}.meta{color:#555}"
    "figure{margin:1.2em 0}img{max-width:100%}figcaption{font-size:.9em;color:#444}"
    "code{background:#f4f4f4;padding:0 .2em;border-radius:3px}details{margin:.8em 0}summary{cursor:pointer}"
)


def table(t: Table) -> str:
    """One table with its caption, header row, body rows and note."""
    head = "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in t.header) + "</tr>"
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in t.rows)
    out = f"<table><caption>{html.escape(t.title)}</caption><thead>{head}</thead><tbody>{body}</tbody></table>"
    return out + (f"<p class='note'>{prose.inline_html(t.note)}</p>" if t.note else "")


def _figure(path: Path, caption: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    cap = html.escape(caption)
    return f"<figure><img src='data:image/png;base64,{data}' alt='{cap}'><figcaption>{cap}</figcaption></figure>"


def section(s: Section, out_dir: Path) -> str:
    parts = [f"<section id='{html.escape(s.anchor)}'><h2>{html.escape(s.title)}</h2>",
             f"<p class='meta'>{prose.inline_html(s.meta)}</p>"]
    if s.findings:
        parts.append("<ul>" + "".join(f"<li>{prose.inline_html(f)}</li>" for f in s.findings) + "</ul>")
    parts += [table(t) for t in s.tables]
    if s.notes:
        parts.append(prose.to_html(s.notes))
    parts += [_figure(out_dir / f.path, f.caption) for f in s.figures]
    if s.details is not None:
        parts.append(f"<details><summary>{html.escape(s.details.title)}</summary>{table(s.details)}</details>")
    parts.append("</section>")
    return "\n".join(parts)


def render(doc: Document, out_dir: Path) -> str:
    """The page; figure paths are read relative to ``out_dir``."""
    toc = "<nav><h2>Contents</h2><ol>" + "".join(
        f"<li><a href='#{html.escape(s.anchor)}'>{html.escape(s.title)}</a></li>" for s in doc.sections) + "</ol></nav>"
    intro = "".join(f"<p>{prose.inline_html(p)}</p>" for p in doc.intro)
    return "\n".join([
        f"<!doctype html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(doc.title)}</title>"
        f"<style>{STYLE}</style></head><body>",
        f"<h1>{html.escape(doc.title)}</h1>", intro, toc,
        *(section(s, Path(out_dir)) for s in doc.sections),
        "</body></html>",
    ])
