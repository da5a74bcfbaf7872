"""Keane-Wolpin parameter tables: the 63 reward parameters, delta and the initial conditions.

The tables ship with the package in `gac/envs/kw/tables/` (`$GAC_KW_DIR` overrides the folder;
provenance in its README.md) and list (category, name, value). Reward parameters are kept in the
model's units: log-wage coefficients unitless, non-pecuniary coefficients in *thousands* of dollars
(the table's dollars / 1000), so rewards are in thousands of dollars per year.
The three coefficients shared by several alternatives (`common_hs_graduate`,
`common_co_graduate`, `military_dropout`) are one parameter each: 63 in all.
A table is refused (ValueError naming the file) if a value is not a number or is NaN/±inf, a
(category, name) row is repeated, or a required row is missing. -1e300 is a legitimate value
(the logit of an impossible lagged choice) and is kept.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

ACTIONS = ("white_collar", "blue_collar", "military", "school", "home")
WHITE_COLLAR, BLUE_COLLAR, MILITARY, SCHOOL, HOME = range(5)
OCCUPATIONS = (WHITE_COLLAR, BLUE_COLLAR, MILITARY)
NUM_ACTIONS = 5
NUM_TYPES = 4
SHARED = ("common_hs_graduate", "common_co_graduate", "military_dropout")
REWARD_CATEGORIES = tuple(f"wage_{a}" for a in ACTIONS[:3]) + tuple(f"nonpec_{a}" for a in ACTIONS)
# The non-pecuniary rewards each shared coefficient enters (one table row per alternative).
SHARED_IN = {
    "common_hs_graduate": tuple(f"nonpec_{a}" for a in ACTIONS),
    "common_co_graduate": tuple(f"nonpec_{a}" for a in ACTIONS),
    "military_dropout": tuple(f"nonpec_{a}" for a in ACTIONS if a != "military"),
}
TABLES = {
    "reestimated": "kw97_extended_reestimated.csv",
    "published": "kw97_extended_published.csv",
}


class KWParams(NamedTuple):
    """Everything read from one parameter table.

    theta: (63,) reward parameters in model units; names[i] = "category.name" (shared ones
    are named "common.<name>"). delta: discount. school_start: (5,) initial schooling values
    (7..11) with probabilities school_start_prob (5,). type_logits: (5, 4) logit of each type
    given initial schooling (type 0 = 0). lag_logits: (5, 2) logits of the lagged choice
    [school, home] given initial schooling. max_school: schooling cap (20). terms maps each
    reward category ("wage_white_collar", ..., "nonpec_home") to its (theta index, covariate).
    """

    theta: np.ndarray
    names: tuple[str, ...]
    delta: float
    school_start: np.ndarray
    school_start_prob: np.ndarray
    type_logits: np.ndarray
    lag_logits: np.ndarray
    max_school: int
    terms: dict[str, tuple[tuple[int, str], ...]]


def kw_data_dir() -> Path:
    """`$GAC_KW_DIR` if set, else the tables shipped with the package (`gac/envs/kw/tables`)."""
    env = os.environ.get("GAC_KW_DIR")
    if env:
        return Path(env)
    return Path(__file__).resolve().parent / "tables"


def resolve_table(table: str | Path) -> Path:
    """A table name ("reestimated" | "published") or a CSV path -> an existing file."""
    path = Path(table)
    if str(table) in TABLES:
        path = kw_data_dir() / TABLES[str(table)]
    if not path.is_file():
        raise FileNotFoundError(
            f"Keane-Wolpin parameter table not found: {path} (the names {', '.join(TABLES)} "
            f"resolve in $GAC_KW_DIR if set, else in the package folder "
            f"{Path(__file__).resolve().parent / 'tables'}; env.table may also be a CSV path)"
        )
    return path


def read_rows(path: Path) -> list[tuple[str, str, float]]:
    """Rows (category, name, value) of a table.

    Raises ValueError naming the file (and the line) on a malformed file: wrong columns, a row
    without exactly three fields, a value that is not a number or is NaN/±inf, or a repeated
    (category, name). -1e300 (an impossible lagged choice) is finite and accepted.
    """
    rows: list[tuple[str, str, float]] = []
    seen: dict[tuple[str, str], int] = {}
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames != ["category", "name", "value"]:
            raise ValueError(
                f"{path}: expected columns category,name,value, got {reader.fieldnames}"
            )
        for r in reader:
            line = reader.line_num
            cat, name, text = r["category"], r["name"], r["value"]
            if None in r or text is None:
                raise ValueError(f"{path}, line {line}: expected 3 fields category,name,value")
            where = f"{path}, line {line} ({cat}, {name})"
            try:
                value = float(text)
            except ValueError:
                raise ValueError(f"{where}: value {text!r} is not a number") from None
            if not np.isfinite(value):
                raise ValueError(f"{where}: value {text!r} is not finite")
            if (cat, name) in seen:
                raise ValueError(f"{where}: duplicated row, first on line {seen[(cat, name)]}")
            seen[(cat, name)] = line
            rows.append((cat, name, value))
    return rows


def load_params(table: str | Path = "reestimated") -> KWParams:
    """Load a KW97-extended table into `KWParams` (63 reward parameters, see module doc)."""
    path = resolve_table(table)
    rows = read_rows(path)
    lookup = {(c, n): v for c, n, v in rows}
    names: list[str] = []
    values: list[float] = []
    terms: dict[str, list[tuple[int, str]]] = {c: [] for c in REWARD_CATEGORIES}
    for cat, name, value in rows:
        if cat not in REWARD_CATEGORIES:
            continue
        scaled = value if cat.startswith("wage_") else value / 1000.0
        key = f"common.{name}" if name in SHARED else f"{cat}.{name}"
        if key in names:
            if not np.isclose(values[names.index(key)], scaled):
                raise ValueError(f"{path}: shared coefficient {name} differs across alternatives")
        else:
            names.append(key)
            values.append(scaled)
        terms[cat].append((names.index(key), name))
    if len(names) != 63:
        raise ValueError(
            f"{path}: expected 63 reward parameters, found {len(names)} (a reward row is missing "
            f"or extra; reward categories: {', '.join(REWARD_CATEGORIES)})"
        )
    for name, cats in SHARED_IN.items():
        missing = [c for c in cats if all(n != name for _, n in terms[c])]
        if missing:
            rows_missing = ", ".join(f"({c}, {name})" for c in missing)
            raise ValueError(f"{path}: missing reward row(s) {rows_missing}")
    words = ("seven", "eight", "nine", "ten", "eleven")
    starts = np.arange(7, 12)
    try:
        prob = np.array([lookup[(f"initial_exp_school_{s}", "probability")] for s in starts])
        type_logits = np.zeros((5, NUM_TYPES))
        for k in range(1, NUM_TYPES):
            low = lookup[(f"type_{k}", "up_to_nine_years_school")]
            high = lookup[(f"type_{k}", "at_least_ten_years_school")]
            type_logits[:, k] = np.where(starts <= 9, low, high)
        lag_logits = np.array(
            [
                [
                    lookup[(f"lagged_choice_1_{c}", f"{w}_years_of_schooling")]
                    for c in ("school", "home")
                ]
                for w in words
            ]
        )
        delta = lookup[("delta", "delta")]
        max_school = int(lookup[("maximum_exp", "school")])
    except KeyError as exc:
        raise ValueError(f"{path}: missing row {exc.args[0]}") from None
    return KWParams(
        theta=np.array(values),
        names=tuple(names),
        delta=float(delta),
        school_start=starts,
        school_start_prob=prob / prob.sum(),
        type_logits=type_logits,
        lag_logits=np.where(lag_logits < -1e100, -np.inf, lag_logits),  # -1e300: impossible
        max_school=max_school,
        terms={c: tuple(t) for c, t in terms.items()},
    )


def param_index(names: tuple[str, ...], key: str) -> int:
    """Index of parameter `key` ("category.name" or "common.name"); ValueError lists options."""
    if key not in names:
        raise ValueError(f"unknown KW reward parameter {key!r}; options: {', '.join(names)}")
    return names.index(key)


def edit_theta(theta: np.ndarray, names: tuple[str, ...], edits: dict[str, float]) -> np.ndarray:
    """theta + edits, where `edits` maps "category.name" to an *additive* change in model units."""
    out = np.array(theta, dtype=float, copy=True)
    for key, delta in edits.items():
        out[param_index(names, key)] += float(delta)
    return out


def parameter_scale(names: tuple[str, ...]) -> np.ndarray:
    """A typical step size per parameter (63,): 0.01 for log-wage coefficients, 0.1 (thousand $)
    for non-pecuniary ones; estimators work in theta / scale so one learning rate fits all."""
    return np.array([0.01 if n.startswith("wage_") else 0.1 for n in names])
