"""State-space enumeration: hand counts, respy's documented totals, brute-force reachability."""

from __future__ import annotations

import numpy as np
import pytest

from gac.envs.kw.params import NUM_ACTIONS, SCHOOL
from gac.envs.kw.states import KWStateSpace, enumerate_period


def _brute_force(horizon: int, starts, max_school: int, caps) -> list[set]:
    """Reachable core states per period by forward search from every initial state."""
    level = {(0, 0, 0, s, lag) for s in starts for lag in (3, 4)}
    out = [level]
    for _ in range(horizon - 1):
        nxt = set()
        for e1, e2, e3, s, _lag in level:
            exps = [e1, e2, e3]
            for a in range(NUM_ACTIONS):
                e = list(exps)
                school = s
                if a < 3:
                    if e[a] >= caps[a]:
                        continue
                    e[a] += 1
                elif a == SCHOOL:
                    if s >= max_school:
                        continue
                    school += 1
                nxt.add((*e, school, a))
        out.append(nxt)
        level = nxt
    return out


def test_hand_countable_small_case():
    # T = 1: schooling 10, lagged school or home: 2 states. T = 2: each of the 5 actions gives one
    # state. T = 3: the pair (first, last) of actions fixes the state: 25 more -> 2 + 5 + 25 = 32.
    for horizon, expected in ((1, 2), (2, 7), (3, 32)):
        space = KWStateSpace(horizon, starts=[10])
        assert space.num_core_states() == expected
        assert space.num_states() == 4 * expected


@pytest.mark.parametrize("caps", [None, (2, 1, 0)])
def test_enumeration_equals_brute_force_reachability(caps):
    horizon, starts, max_school = 6, np.arange(7, 12), 12
    space = KWStateSpace(horizon, starts, max_school, caps)
    truth = _brute_force(horizon, starts, max_school, space.caps)
    for k in range(horizon):
        got = {tuple(int(v) for v in row) for row in space.periods[k].states}
        assert got == truth[k], f"period {k}"


def test_children_apply_the_action(model6):
    space = model6.space
    for k in range(space.horizon - 1):
        per, nxt = space.periods[k], space.periods[k + 1]
        for a in range(NUM_ACTIONS):
            ok = per.admissible[:, a]
            moved = per.states[ok].astype(int).copy()
            if a < 3:
                moved[:, a] += 1
            elif a == SCHOOL:
                moved[:, 3] += 1
            moved[:, 4] = a
            np.testing.assert_array_equal(nxt.states[per.child[ok, a]], moved)


def test_kw94_documented_total():
    # KW 1994 (respy kw_94_one): T = 40, 4 choices (no military: cap 0), schooling starts at 10.
    space = KWStateSpace(40, starts=[10], max_school=20, exp_caps=(40, 40, 0))
    assert space.num_core_states() == 317_367


def test_kw97_first_periods_by_hand():
    # Period 0: 5 starting schoolings x lagged {school, home} = 10. Period 1: one occupation year
    # (3 x 5 schoolings, lag = that occupation) + one school year (schooling 8..12, lag school)
    # + home (5 schoolings, lag home) = 25.
    counts = [len(enumerate_period(k, np.arange(7, 12), 20, (50, 50, 50))) for k in range(2)]
    assert counts == [10, 25]


@pytest.mark.slow
def test_kw97_extended_documented_total():
    assert KWStateSpace(50).num_states() == 59_306_140


def test_bad_arguments():
    with pytest.raises(ValueError, match="horizon"):
        KWStateSpace(0)
    with pytest.raises(ValueError, match="exp_caps"):
        KWStateSpace(3, exp_caps=(1, 2))
    with pytest.raises(ValueError, match="initial state"):
        KWStateSpace(2).initial_index(np.array([12]), np.array([4]))
