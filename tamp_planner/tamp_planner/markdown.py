"""The one Markdown table builder of the tables the tools print (`tamp sweep`, `tamp
report`, `tamp bench`): the docs paste them unchanged."""

from __future__ import annotations

from collections.abc import Iterable, Sequence


def table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """A Markdown table: the header, the rule, then one line per row of cells (strings),
    each row as long as the header."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        if len(row) != len(header):
            raise ValueError(f"a row of {len(row)} cells under {len(header)} columns")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)
