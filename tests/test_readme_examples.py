"""The README's whole-log example runs as a doctest, exactly as printed."""

from __future__ import annotations

import doctest
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_the_whole_log_example_runs_as_a_doctest():
    text = README.read_text(encoding="utf-8")
    block = text.split("**A whole log in five lines**", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    assert block.count(">>>") >= 4
    test = doctest.DocTestParser().get_doctest(block, {}, "README whole-log example", str(README), 0)
    result = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS).run(test)
    assert result.failed == 0 and result.attempted >= 4
