"""Report numbers in fixed notation, one run shown as its value, wide grids turned on their side."""

from __future__ import annotations

import pytest

from gac.report.formatting import MAX_COLUMNS, grid, mean_std, number


@pytest.mark.parametrize(
    ("value", "digits", "text"),
    [
        (377.2, 4, "377.2"),
        (37455.3, 4, "37455"),
        (150.3, 2, "150"),
        (0.0018, 2, "0.0018"),
        (0.00375, 4, "0.00375"),
        (15.0, 4, "15"),
        (-3.0, 4, "-3"),
        (0.0, 4, "0"),
        (1e-9, 2, "0.000000001"),
        (float("nan"), 4, "nan"),
    ],
)
def test_numbers_are_in_fixed_notation(value: float, digits: int, text: str) -> None:
    assert number(value, digits) == text
    assert "e" not in number(value, digits).replace("nan", "")


def test_one_value_is_shown_alone_and_several_with_their_spread() -> None:
    assert mean_std([]) == "-"
    assert mean_std([967.04]) == "967"
    assert mean_std([100.0, 400.0]) == "250 ± 212"  # sample std 212.1: every integer digit kept


def test_a_wide_grid_with_few_rows_is_transposed() -> None:
    columns = [f"c{i}" for i in range(MAX_COLUMNS + 1)]
    lines = grid("metric", ["env"], columns, lambda r, c: f"{r}/{c}")
    assert lines[0] == "| metric | env |"
    assert lines[2] == "| c0 | env/c0 |" and len(lines) == 2 + len(columns)
    narrow = grid("metric", ["e1", "e2"], ["a", "b"], lambda r, c: f"{r}/{c}")
    assert narrow == [
        "| metric | a | b |",
        "|---|---|---|",
        "| e1 | e1/a | e1/b |",
        "| e2 | e2/a | e2/b |",
    ]
