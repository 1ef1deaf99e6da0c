"""The fenced code blocks of a Markdown page, run as a reader would run them (the README's and the docs' tests).

- ``python`` blocks with ``>>>`` prompts run as doctests, exactly as printed;
  other ``python`` blocks run as a script;
- ``bash`` blocks run in ``bash -euo pipefail``, with the test's interpreter
  and its ``rovo`` first on ``PATH``;
- ``text`` blocks are output shown to the reader, not run.

A page's blocks run in order in one folder, so a later block reads what an
earlier one wrote.
"""

from __future__ import annotations

import contextlib
import doctest
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

#: The languages a page's blocks may have: run (python, bash) or shown (text).
LANGUAGES = ("python", "bash", "text")

_FENCE = re.compile(r"^```([\w-]*)[^\n]*\n(.*?)^```[ \t]*$", re.S | re.M)


@dataclass(frozen=True)
class Block:
    """One fenced block: its language, its code and the line of the page it starts on."""

    language: str
    code: str
    line: int

    def where(self, page: Path) -> str:
        return f"{page.name}, line {self.line}"


def blocks(text: str) -> list[Block]:
    """The fenced code blocks of a Markdown text, in order."""
    return [Block(m.group(1), m.group(2), text.count("\n", 0, m.start()) + 1) for m in _FENCE.finditer(text)]


def run_doctest(code: str, name: str, page: Path, line: int = 0, globs: dict | None = None) -> doctest.TestResults:
    """Run ``code`` as a doctest (``...`` matches anything); the results (failures are reported on stdout)."""
    test = doctest.DocTestParser().get_doctest(code, dict(globs or {}), name, str(page), line)
    return doctest.DocTestRunner(optionflags=doctest.ELLIPSIS).run(test)


@contextlib.contextmanager
def _inside(folder: Path):
    previous = Path.cwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(previous)


def run_block(block: Block, page: Path, folder: Path, timeout: float = 300) -> None:
    """Run one block in ``folder``; an ``AssertionError`` naming the page and line if it fails."""
    assert block.language in LANGUAGES, f"{block.where(page)}: a {block.language or 'plain'!r} block (use one of {LANGUAGES})"
    if block.language == "text":
        return
    if block.language == "bash":
        env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
               "OPENBLAS_NUM_THREADS": "1"}
        proc = subprocess.run(["bash", "-euo", "pipefail", "-c", block.code], cwd=folder, env=env, capture_output=True,
                              text=True, timeout=timeout)
        assert proc.returncode == 0, f"{block.where(page)}: exit code {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
        return
    with _inside(folder):
        if ">>>" in block.code:
            result = run_doctest(block.code, block.where(page), page, block.line)
            assert result.failed == 0 and result.attempted > 0, f"{block.where(page)}: {result}"
        else:
            exec(compile(block.code, block.where(page), "exec"), {"__name__": "__main__"})
