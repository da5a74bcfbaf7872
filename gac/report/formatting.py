"""How a report writes numbers and tables: fixed notation, counts not fake spreads, narrow grids.

- `number`: fixed notation at a number of significant digits (377.2, 150, 0.0018; never 1.5e+02);
- `mean_std`: `mean ± std` over several values, the value alone for one (no `± 0`);
- `grid`: a Markdown table of cells by (row, column) that turns itself on its side when it would
  be wider than tall (a reward-quality sweep has one env and a dozen columns: a column per env
  and a row per algorithm reads better than one 800-character line).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

# a grid with more columns than this, and fewer rows than columns, is written transposed
MAX_COLUMNS = 6


def number(value: float, digits: int = 4) -> str:
    """`value` in fixed notation with `digits` significant digits (at least every integer
    digit), trailing zeros dropped: 377.2, 37455, 150, 0.0018, -3, nan."""
    value = float(value)
    if not math.isfinite(value):
        return str(value)
    if value == 0:
        return "0"
    magnitude = math.floor(math.log10(abs(value)))
    decimals = max(0, digits - 1 - magnitude)
    text = f"{value:.{decimals}f}"
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def mean_std(values: Sequence[float]) -> str:
    """`mean ± std` (sample std, two significant digits) over two or more values, the value
    itself for one, `-` for none."""
    if not len(values):
        return "-"
    if len(values) == 1:
        return number(values[0])
    return f"{number(np.mean(values))} ± {number(np.std(values, ddof=1), 2)}"


def grid(
    corner: str,
    rows: Sequence[str],
    columns: Sequence[str],
    cell: Callable[[str, str], str],
) -> list[str]:
    """Markdown lines of a table with `cell(row, column)` at each place, `corner` top left.

    With more than `MAX_COLUMNS` columns and fewer rows than columns the table is written
    transposed (the columns become rows), so it stays readable on a page."""
    if len(columns) > MAX_COLUMNS and len(rows) < len(columns):
        body = [[cell(r, c) for r in rows] for c in columns]
        return _lines(corner, list(columns), list(rows), body)
    body = [[cell(r, c) for c in columns] for r in rows]
    return _lines(corner, list(rows), list(columns), body)


def _lines(corner: str, rows: list[str], columns: list[str], body: list[list[str]]) -> list[str]:
    lines = [f"| {corner} | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
    lines += [f"| {r} | " + " | ".join(cells) + " |" for r, cells in zip(rows, body, strict=True)]
    return lines
