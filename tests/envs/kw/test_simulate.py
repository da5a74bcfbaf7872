"""Initial conditions, simulation vs exact occupancy, seeding, demo files."""

from __future__ import annotations

import numpy as np
import pytest

from gac.envs.kw.occupancy import state_occupancy
from gac.envs.kw.params import NUM_ACTIONS
from gac.envs.kw.simulate import (
    action_shares,
    initial_distribution,
    load_demos,
    save_demos,
    simulate,
)
from gac.envs.kw.solve import solve
from gac.envs.kw.states import LAG, SCHOOLING


def test_initial_distribution(model4):
    p0 = initial_distribution(model4)
    assert p0.sum() == pytest.approx(1.0)
    states = model4.space.periods[0].states
    # seven years of schooling: the lagged choice is home with probability one
    seven_school = (states[:, SCHOOLING] == 7) & (states[:, LAG] == 3)
    assert p0[:, seven_school].sum() == 0.0
    by_school = [p0[:, states[:, SCHOOLING] == s].sum() for s in range(7, 12)]
    np.testing.assert_allclose(by_school, model4.params.school_start_prob)


def test_simulated_shares_match_exact_occupancy(model6):
    sol = solve(model6, model6.params.theta)
    occ = state_occupancy(model6, sol.log_policy, initial_distribution(model6))
    for d in occ:
        assert d.sum() == pytest.approx(1.0)
    exact = action_shares(sol.log_policy, occ)
    n = 20_000
    demos = simulate(model6, sol, n, np.random.default_rng(3))
    sim = np.stack([np.bincount(demos.action[:, k], minlength=NUM_ACTIONS) / n for k in range(6)])
    sd = np.sqrt(exact * (1 - exact) / n)
    assert np.all(np.abs(sim - exact) <= 4.5 * sd + 1e-12)


def test_same_seed_same_demos_and_file_round_trip(model4, tmp_path):
    sol = solve(model4, model4.params.theta)
    a = simulate(model4, sol, 50, np.random.default_rng(7))
    b = simulate(model4, sol, 50, np.random.default_rng(7))
    np.testing.assert_array_equal(a.action, b.action)
    save_demos(tmp_path / "d.npz", a)
    c = load_demos(tmp_path / "d.npz")
    np.testing.assert_array_equal(c.state, a.state)
    (tmp_path / "bad.npz").write_bytes(b"junk")
    with pytest.raises(ValueError, match="not a Keane-Wolpin demonstrations file"):
        load_demos(tmp_path / "bad.npz")
    with pytest.raises(ValueError, match="num_agents"):
        simulate(model4, sol, 0, np.random.default_rng(0))
