"""Keane-Wolpin parameter tables: the 63 reward parameters, delta and the initial conditions.

The tables in `../shared/kw/` list (category, name, value). Reward parameters are kept in the
model's units: log-wage coefficients unitless, non-pecuniary coefficients in *thousands* of dollars
(the table's dollars / 1000), so rewards are in thousands of dollars per year.
The three coefficients shared by several alternatives (`common_hs_graduate`,
`common_co_graduate`, `military_dropout`) are one parameter each: 63 in all.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

import gac

ACTIONS = ("white_collar", "blue_collar", "military", "school", "home")
WHITE_COLLAR, BLUE_COLLAR, MILITARY, SCHOOL, HOME = range(5)
OCCUPATIONS = (WHITE_COLLAR, BLUE_COLLAR, MILITARY)
NUM_ACTIONS = 5
NUM_TYPES = 4
SHARED = ("common_hs_graduate", "common_co_graduate", "military_dropout")
REWARD_CATEGORIES = tuple(f"wage_{a}" for a in ACTIONS[:3]) + tuple(f"nonpec_{a}" for a in ACTIONS)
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
    """`$GAC_KW_DIR` if set, else `<repo root>/../shared/kw` (the repo root holds `gac/`)."""
    env = os.environ.get("GAC_KW_DIR")
    if env:
        return Path(env)
    return Path(gac.__file__).resolve().parents[1].parent / "shared" / "kw"


def resolve_table(table: str | Path) -> Path:
    """A table name ("reestimated" | "published") or a CSV path -> an existing file."""
    path = Path(table)
    if str(table) in TABLES:
        path = kw_data_dir() / TABLES[str(table)]
    if not path.is_file():
        raise FileNotFoundError(
            f"Keane-Wolpin parameter table not found: {path} (set GAC_KW_DIR or env.table to "
            f"the folder/CSV; names: {', '.join(TABLES)})"
        )
    return path


def read_rows(path: Path) -> list[tuple[str, str, float]]:
    """Rows (category, name, value) of a table; raises ValueError on a malformed file."""
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames != ["category", "name", "value"]:
            raise ValueError(
                f"{path}: expected columns category,name,value, got {reader.fieldnames}"
            )
        return [(r["category"], r["name"], float(r["value"])) for r in reader]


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
        raise ValueError(f"{path}: expected 63 reward parameters, found {len(names)}")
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
