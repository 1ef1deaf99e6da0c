"""A :class:`~rovo.report.document.Document` as Markdown (figures linked, not embedded)."""

from __future__ import annotations

from rovo.studies.tables import Table
from rovo.report import prose
from rovo.report.document import Document, Section


def _escape_cell(text: str) -> str:
    return text.replace("|", "\\|")


def table(t: Table) -> str:
    """A caption line, the table, and its note."""
    lines = [f"**{t.title}**", "", "| " + " | ".join(map(_escape_cell, t.header)) + " |", "|" + "---|" * len(t.header)]
    lines += ["| " + " | ".join(map(_escape_cell, row)) + " |" for row in t.rows]
    if t.note:
        lines += ["", prose.inline_markdown(t.note)]
    return "\n".join(lines)


def section(s: Section) -> str:
    parts = [f'<a id="{s.anchor}"></a>\n\n## {s.title}', prose.inline_markdown(s.meta)]
    if s.findings:
        parts.append("\n".join(f"- {prose.inline_markdown(f)}" for f in s.findings))
    parts += [table(t) for t in s.tables]
    if s.notes:
        parts.append(prose.to_markdown(s.notes))
    parts += [f"![{f.caption}]({f.path})\n\n*{f.caption}*" for f in s.figures]
    if s.details is not None:
        parts.append(f"<details><summary>{s.details.title}</summary>\n\n{table(s.details)}\n\n</details>")
    return "\n\n".join(parts)


def render(doc: Document) -> str:
    """The report as Markdown."""
    toc = "\n".join(f"{k}. [{s.title}](#{s.anchor})" for k, s in enumerate(doc.sections, start=1))
    intro = "\n\n".join(prose.inline_markdown(p) for p in doc.intro)
    return "\n\n".join([f"# {doc.title}", intro, "## Contents", toc, *(section(s) for s in doc.sections)]) + "\n"
