"""A table of text cells, as the report shows it (a neutral module: the experiments and the benchmark build them)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Table:
    """A table of text cells: a title, the column headings, the rows and a note printed under it."""

    title: str
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    note: str = ""

    def __post_init__(self):
        bad = [row for row in self.rows if len(row) != len(self.header)]
        if bad:
            raise ValueError(f"rows must have {len(self.header)} cells like the header, got {bad[0]!r}")
