"""The whole-log example of the documentation (docs/control-loop.md, "A whole log in five lines") runs as a doctest, exactly as printed."""

from __future__ import annotations

from pathlib import Path

from support.code_blocks import run_doctest

PAGE = Path(__file__).resolve().parents[1] / "docs" / "control-loop.md"


def test_the_whole_log_example_runs_as_a_doctest():
    text = PAGE.read_text(encoding="utf-8")
    block = text.split("**A whole log in five lines**", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    assert block.count(">>>") >= 4
    result = run_doctest(block, "whole-log example", PAGE)
    assert result.failed == 0 and result.attempted >= 4
