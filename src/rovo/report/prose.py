"""Docstring prose (an experiment's notes) as paragraphs and bullet lists, rendered as HTML or Markdown.

The notes are written as reStructuredText-flavoured docstrings: paragraphs
separated by blank lines, ``*`` bullets with indented continuation lines,
code in double backticks or single backticks, and Sphinx roles such as
``:mod:`rovo.tuning``` or ``:class:`~rovo.sim.Trace```. Code and roles
become code spans (a role's ``~`` keeps only the last component), and
references to the internal specification ("SPEC 1.1") are dropped.
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass

_BULLET = re.compile(r"^[*-]\s+")
# ``code``, :role:`target`, `code` — in that order of precedence
_CODE = re.compile(r"``(?P<double>.+?)``|:[a-z]+:`(?P<role>[^`]+)`|`(?P<single>[^`]+)`")
_SPEC = re.compile(r"(?:,\s*|\s*\()?\bSPEC\s+\d+(?:\.\d+)*\)?")


@dataclass(frozen=True)
class Paragraph:
    text: str


@dataclass(frozen=True)
class Bullets:
    items: tuple[str, ...]


def blocks(text: str) -> list[Paragraph | Bullets]:
    """Split prose into paragraphs and bullet lists (lines of an item or paragraph joined by spaces)."""
    out: list[Paragraph | Bullets] = []
    for chunk in re.split(r"\n\s*\n", text.strip()):
        lines = [line.strip() for line in chunk.splitlines() if line.strip()]
        lead, items = [], []
        for line in lines:
            if _BULLET.match(line):
                items.append(_BULLET.sub("", line))
            elif items:
                items[-1] += " " + line
            else:
                lead.append(line)
        if lead:
            out.append(Paragraph(" ".join(lead)))
        if items:
            if out and isinstance(out[-1], Bullets):  # one list across blank lines between items
                out[-1] = Bullets(out[-1].items + tuple(items))
            else:
                out.append(Bullets(tuple(items)))
    return out


def _code_text(match: re.Match) -> str:
    if match.group("role") is not None:
        target = match.group("role")
        return target.rsplit(".", 1)[-1] if target.startswith("~") else target
    return match.group("double") if match.group("double") is not None else match.group("single")


def _drop_spec(text: str) -> str:
    def keep_bracket(match: re.Match) -> str:
        found = match.group(0)
        # "(... SPEC 1.1)" keeps its closing bracket; "(SPEC 6)" goes entirely
        return ")" if found.endswith(")") and not found.lstrip(", ").startswith("(") else ""

    return _SPEC.sub(keep_bracket, text)


def inline_html(text: str) -> str:
    """One line of prose as HTML: escaped, code spans as ``<code>``, SPEC references dropped."""
    out, last = [], 0
    for match in _CODE.finditer(text):
        out.append(html.escape(_drop_spec(text[last:match.start()])))
        out.append(f"<code>{html.escape(_code_text(match))}</code>")
        last = match.end()
    out.append(html.escape(_drop_spec(text[last:])))
    return "".join(out)


def inline_markdown(text: str) -> str:
    """One line of prose as Markdown: code spans in single backticks, roles unwrapped, SPEC references dropped."""
    out, last = [], 0
    for match in _CODE.finditer(text):
        out.append(_drop_spec(text[last:match.start()]))
        code = _code_text(match)
        fence = "``" if "`" in code else "`"
        out.append(f"{fence}{code}{fence}")
        last = match.end()
    out.append(_drop_spec(text[last:]))
    return "".join(out)


def to_html(text: str) -> str:
    """Prose as ``<p>`` paragraphs and ``<ul>`` lists."""
    parts = []
    for block in blocks(text):
        if isinstance(block, Paragraph):
            parts.append(f"<p>{inline_html(block.text)}</p>")
        else:
            parts.append("<ul>" + "".join(f"<li>{inline_html(item)}</li>" for item in block.items) + "</ul>")
    return "\n".join(parts)


def to_markdown(text: str) -> str:
    """Prose as Markdown paragraphs and ``-`` lists."""
    parts = []
    for block in blocks(text):
        if isinstance(block, Paragraph):
            parts.append(inline_markdown(block.text))
        else:
            parts.append("\n".join(f"- {inline_markdown(item)}" for item in block.items))
    return "\n\n".join(parts)
