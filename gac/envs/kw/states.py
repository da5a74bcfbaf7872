"""Keane-Wolpin state space, enumerated period by period with child indices per action.

A core state at period k (k = 0..T-1, age 16 + k) is the row
    (exp_white_collar, exp_blue_collar, exp_military, schooling, lagged_choice)
and the full state adds the latent type (0..3), which never changes, so every period's arrays are
shared by the four types. Only reachable states are kept: schooling s needs a start s0 <= s (from
7..11) with occupation years + (s - s0) <= k; the lagged choice must have been taken (an occupation
needs its experience > 0, school needs a schooling year added, home needs a spare period); at k = 0
the lagged choice is school or home. With the KW97 layout this gives respy's documented totals
(KW94: 317,367 states at T = 40; KW97 extended: 59,306,140 at T = 50 with four types).
Transitions are deterministic: an action adds one year to its own experience (school one year of
schooling) and becomes the lagged choice. School is inadmissible at the schooling cap, and an
occupation at its experience cap when one is set.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gac.envs.kw.params import HOME, NUM_ACTIONS, NUM_TYPES, OCCUPATIONS, SCHOOL

E_WC, E_BC, E_MIL, SCHOOLING, LAG = range(5)
COLUMNS = ("exp_white_collar", "exp_blue_collar", "exp_military", "schooling", "lagged_choice")


class Period(NamedTuple):
    """One period's core states.

    states: (S_k, 5) int16 rows as in COLUMNS. child: (S_k, A) int32 index of the next-period
    state reached by each action (0 where inadmissible or at the last period, masked by
    `admissible`). admissible: (S_k, A) bool.
    """

    states: np.ndarray
    child: np.ndarray
    admissible: np.ndarray


def _school_tables(starts: np.ndarray, max_school: int) -> tuple[np.ndarray, np.ndarray]:
    """For schooling s = min(starts)..max_school: the largest start <= s and < s (-10**4: none)."""
    values = np.arange(int(starts.min()), max_school + 1)
    le = np.array([starts[starts <= s].max() if (starts <= s).any() else -(10**4) for s in values])
    lt = np.array([starts[starts < s].max() if (starts < s).any() else -(10**4) for s in values])
    return le, lt


def enumerate_period(
    k: int, starts: np.ndarray, max_school: int, caps: tuple[int, int, int]
) -> np.ndarray:
    """All reachable core states of period k, (S_k, 5) int16, in lexicographic order of COLUMNS."""
    starts = np.asarray(starts)
    s_min = int(starts.min())
    shape = (min(k, caps[0]) + 1, min(k, caps[1]) + 1, min(k, caps[2]) + 1)
    shape = shape + (max_school - s_min + 1, NUM_ACTIONS)
    grid = np.indices(shape, dtype=np.int16).reshape(5, -1)
    e = grid[:3]
    school = grid[3] + s_min
    lag = grid[4]
    occ = e.sum(0, dtype=np.int32)
    le, lt = _school_tables(starts, max_school)
    s0_le = le[grid[3]]
    s0_lt = lt[grid[3]]
    base = occ + (school - s0_le)  # fewest periods needed to reach (e, school)
    if k == 0:
        keep = (occ == 0) & (school == s0_le) & ((lag == SCHOOL) | (lag == HOME))
    else:
        keep = np.zeros(lag.shape, dtype=bool)
        for j in OCCUPATIONS:
            keep |= (lag == j) & (e[j] >= 1) & (base <= k)
        keep |= (lag == SCHOOL) & (occ + (school - s0_lt) <= k)
        keep |= (lag == HOME) & (base <= k - 1)
    rows = np.stack([e[0], e[1], e[2], school, lag], axis=1)[keep]
    return rows.astype(np.int16)


def _linear_key(states: np.ndarray, dims: np.ndarray, s_min: int) -> np.ndarray:
    """Row-major index of states in a dense grid of shape `dims` (no bounds checks)."""
    cols = states.astype(np.int64)
    cols[:, SCHOOLING] -= s_min
    key = np.zeros(len(states), dtype=np.int64)
    for c in range(5):
        key = key * dims[c] + cols[:, c]
    return key


class KWStateSpace:
    """Reachable states for a horizon T: `periods[k]` holds period k's core states and children.

    Arguments: horizon T (1..), schooling starts (default 7..11), max_school (school cap, 20),
    exp_caps (None or one cap for every occupation, or three caps) on occupation experience.
    """

    def __init__(
        self,
        horizon: int,
        starts: np.ndarray | None = None,
        max_school: int = 20,
        exp_caps: int | tuple[int, int, int] | None = None,
    ) -> None:
        if horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {horizon}")
        starts = np.arange(7, 12) if starts is None else np.asarray(starts, dtype=int)
        if starts.size == 0 or starts.max() > max_school:
            raise ValueError(f"schooling starts {starts} must be non-empty and <= max_school")
        if exp_caps is None:
            caps = (horizon, horizon, horizon)
        elif np.isscalar(exp_caps):
            caps = (int(exp_caps),) * 3
        else:
            caps = tuple(int(c) for c in exp_caps)
        if len(caps) != 3 or min(caps) < 0:
            raise ValueError(
                f"exp_caps must be a non-negative int or three of them, got {exp_caps}"
            )
        self.horizon = int(horizon)
        self.starts = starts
        self.max_school = int(max_school)
        self.caps = caps
        self.num_types = NUM_TYPES
        states = [enumerate_period(k, starts, max_school, caps) for k in range(horizon)]
        self.periods = [self._link(k, states) for k in range(horizon)]
        self._initial = {(int(r[SCHOOLING]), int(r[LAG])): i for i, r in enumerate(states[0])}

    def _link(self, k: int, states: list[np.ndarray]) -> Period:
        """Child indices of period k's states in period k + 1 (deterministic transitions)."""
        cur = states[k]
        admissible = np.ones((len(cur), NUM_ACTIONS), dtype=bool)
        for j in OCCUPATIONS:
            admissible[:, j] = cur[:, j] < self.caps[j]
        admissible[:, SCHOOL] = cur[:, SCHOOLING] < self.max_school
        child = np.zeros((len(cur), NUM_ACTIONS), dtype=np.int32)
        if k == self.horizon - 1:
            return Period(cur, child, admissible)
        nxt = states[k + 1]
        s_min = int(self.starts.min())
        dims = np.array([*(nxt[:, c].max() + 2 for c in range(3)), self.max_school - s_min + 2, 5])
        lookup = np.full(int(np.prod(dims)), -1, dtype=np.int32)
        lookup[_linear_key(nxt, dims, s_min)] = np.arange(len(nxt), dtype=np.int32)
        for a in range(NUM_ACTIONS):
            moved = cur.copy()
            if a in OCCUPATIONS:
                moved[:, a] += 1
            elif a == SCHOOL:
                moved[:, SCHOOLING] += 1
            moved[:, LAG] = a
            ok = admissible[:, a]
            idx = lookup[_linear_key(moved[ok], dims, s_min)]
            if (idx < 0).any():
                raise RuntimeError(f"period {k}: action {a} leads outside the enumerated states")
            child[ok, a] = idx
        return Period(cur, child, admissible)

    def num_core_states(self) -> int:
        """States per type, summed over periods."""
        return int(sum(len(p.states) for p in self.periods))

    def num_states(self) -> int:
        """All states (core states x types)."""
        return self.num_types * self.num_core_states()

    def initial_index(self, school: np.ndarray, lag: np.ndarray) -> np.ndarray:
        """Period-0 state index of agents with initial `school` and lagged choice `lag`."""
        try:
            return np.array(
                [self._initial[(int(s), int(g))] for s, g in zip(school, lag, strict=True)]
            )
        except KeyError as exc:
            raise ValueError(
                f"(schooling, lagged choice) {exc.args[0]} is not an initial state"
            ) from None
