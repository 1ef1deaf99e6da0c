"""Saving a command's figure by its file name: PNG, SVG, or a self-contained HTML page holding the SVG.

``rovo estimate --plot FILE`` and ``rovo inspect --plot FILE`` draw with
Matplotlib's Agg backend (imported on first use, so the command line starts
without it) and save by the suffix of ``FILE``: ``.png``, ``.svg``, or
``.html`` / ``.htm``, a page with the figure inline as SVG, no script and no
other file or network access, which any browser opens as it is. Every file
is written atomically (:mod:`rovo._util.atomic`).
"""

from __future__ import annotations

import html
import io
import re
from pathlib import Path

from rovo._util import atomic

__all__ = ["PLOT_SUFFIXES", "check_plot_path", "new_figure", "save_plot"]

#: The suffixes ``--plot`` takes.
PLOT_SUFFIXES = (".png", ".svg", ".html", ".htm")

#: The page around an HTML plot's SVG.
PAGE = ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'><title>{title}</title>"
        "<style>body{{font-family:system-ui,sans-serif;margin:1em}}svg{{max-width:100%;height:auto}}</style>"
        "</head><body><h1 style='font-size:1.2em'>{title}</h1>\n{svg}\n</body></html>\n")


def check_plot_path(path) -> Path:
    """``path`` as a ``Path`` if its suffix is one of :data:`PLOT_SUFFIXES`, else a ``ValueError`` naming them."""
    path = Path(path)
    if path.suffix.lower() not in PLOT_SUFFIXES:
        raise ValueError(f"--plot {path}: the file's suffix chooses the format: .png, .svg or .html "
                         f"(got {path.suffix or 'no suffix'!r})")
    return path


def new_figure(height: float, width: float = 12.0):
    """An empty Matplotlib figure (inches) on the Agg backend, laid out by Matplotlib's constrained layout."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    matplotlib.rcParams["svg.fonttype"] = "none"  # an SVG's labels stay text: searchable, and the page's font
    return plt.figure(figsize=(width, height), layout="constrained")


def _svg(fig) -> str:
    buffer = io.StringIO()
    fig.savefig(buffer, format="svg")  # text as text (svg.fonttype, new_figure)
    text = buffer.getvalue()
    text = re.sub(r"\s*<metadata>.*?</metadata>", "", text, count=1, flags=re.S)  # creator and date: not the figure's
    return text[text.index("<svg"):]  # the page gives the document type; the XML prolog has no place in HTML


def save_plot(fig, path, title: str) -> Path:
    """Save ``fig`` to ``path`` in the format of its suffix (module docstring), atomically, and close it."""
    import matplotlib.pyplot as plt

    path = check_plot_path(path)
    try:
        if path.suffix.lower() in (".html", ".htm"):
            atomic.write_text(path, PAGE.format(title=html.escape(title), svg=_svg(fig)))
        else:
            with atomic.atomic_file(path) as tmp:
                fig.savefig(tmp, format=path.suffix.lower().lstrip("."), dpi=100)
    finally:
        plt.close(fig)
    return path
