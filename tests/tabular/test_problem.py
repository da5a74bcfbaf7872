"""Problem files (gac.tabular.problem) and demonstration files (.npz, .csv): round trips and the
errors that name what is wrong."""

from __future__ import annotations

import numpy as np
import pytest

from gac.envs.gridworld import make_gridworld
from gac.tabular import Demonstrations, LinearReward, TabularMDP, sample_demonstrations
from gac.tabular.problem import load_tabular_problem, make_problem, save_tabular_problem
from tests.tabular.conftest import make_mdp, random_transitions


@pytest.mark.parametrize("horizon", [None, 5])
def test_a_saved_problem_loads_back_equal(tmp_path, horizon) -> None:
    world = make_gridworld(horizon=horizon)
    path = save_tabular_problem(tmp_path / "model.npz", world)
    back = load_tabular_problem(path)
    assert abs(back.mdp.P - world.mdp.P).max() == 0.0
    np.testing.assert_array_equal(back.mdp.initial, world.mdp.initial)
    np.testing.assert_array_equal(back.reward.features, world.reward.features)
    np.testing.assert_array_equal(back.theta_true, world.theta_true)
    assert back.feature_names == ("color_0", "color_1", "color_2", "goal")
    assert (back.mdp.gamma, back.mdp.horizon) == (0.9, horizon)
    assert [p.name for p in tmp_path.iterdir()] == ["model.npz"]  # no temporary left


def test_dense_transitions_and_defaults(tmp_path) -> None:
    rng = np.random.default_rng(0)
    P = random_transitions(rng, 4, 2)
    features = rng.normal(size=(4, 2, 3))
    np.savez(tmp_path / "m.npz", transitions=P, initial=np.full(4, 0.25), features=features,
             gamma=0.95)  # fmt: skip
    problem = load_tabular_problem(tmp_path / "m.npz")
    assert problem.mdp.horizon is None and problem.theta_true is None
    assert problem.feature_names == ("theta_0", "theta_1", "theta_2")
    np.testing.assert_allclose(problem.mdp.P.toarray().reshape(4, 2, 4), P)


def _arrays() -> dict:
    rng = np.random.default_rng(1)
    return {
        "transitions": random_transitions(rng, 3, 2),
        "initial": np.full(3, 1 / 3),
        "features": rng.normal(size=(3, 2, 2)),
        "gamma": 0.9,
    }


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"features": None}, "lacks \\['features'\\]"),
        ({"transitions": None}, "no transitions"),
        ({"features": np.zeros((3, 2))}, "features must have shape \\(S, A, d\\)"),
        ({"features": np.zeros((3, 4, 2))}, "features have shape"),
        ({"transitions": np.full((3, 2, 3), 0.5)}, "rows must sum to 1"),
        ({"gamma": 1.5}, "gamma must be in"),
        ({"theta_true": np.zeros(3)}, "theta_true must be 2 finite numbers"),
        ({"feature_names": np.array(["a", "a"])}, "2 distinct names"),
        (
            {
                "transitions": None,
                "transition_rows": np.array([0, 9]),
                "transition_cols": np.array([0, 1]),
                "transition_probs": np.array([1.0, 1.0]),
            },
            "transition_rows must lie in",
        ),  # fmt: skip
    ],
)
def test_a_malformed_problem_file_names_the_file_and_the_problem(tmp_path, edit, message) -> None:
    arrays = {**_arrays(), **edit}
    path = tmp_path / "bad.npz"
    np.savez(path, **{k: v for k, v in arrays.items() if v is not None})
    with pytest.raises(ValueError, match=message) as info:
        load_tabular_problem(path)
    assert str(path) in str(info.value)


def test_a_missing_or_corrupt_problem_file(tmp_path) -> None:
    with pytest.raises(ValueError, match="not found"):
        load_tabular_problem(tmp_path / "none.npz")
    (tmp_path / "junk.npz").write_bytes(b"not an npz")
    with pytest.raises(ValueError, match="cannot read tabular problem file"):
        load_tabular_problem(tmp_path / "junk.npz")


def test_make_problem_checks_that_the_parts_fit() -> None:
    mdp = make_mdp(0, S=4, A=2)
    with pytest.raises(ValueError, match="MDP has S=4, A=2"):
        make_problem(mdp, LinearReward(np.zeros((4, 3, 2))))
    with pytest.raises(ValueError, match="NaN or infinite"):
        make_problem(mdp, LinearReward(np.full((4, 2, 2), np.nan)))


def _demos(seed: int = 0) -> Demonstrations:
    mdp = TabularMDP(random_transitions(np.random.default_rng(seed), 5, 3), np.full(5, 0.2), 0.9)
    policy = np.full((5, 3), 1 / 3)
    return sample_demonstrations(mdp, policy, 4, np.random.default_rng(seed), length=6)


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_demonstration_files_round_trip(tmp_path, suffix) -> None:
    demos = _demos()
    demos.save(tmp_path / f"d{suffix}")
    back = Demonstrations.load(tmp_path / f"d{suffix}")
    np.testing.assert_array_equal(back.states, demos.states)
    np.testing.assert_array_equal(back.actions, demos.actions)
    assert [p.name for p in tmp_path.iterdir()] == [f"d{suffix}"]


def test_csv_rows_may_come_in_any_order_and_with_extra_columns(tmp_path) -> None:
    demos = _demos(1)
    n, length = demos.states.shape
    rows = [
        f"{s},{a},{10 + t},{k},x"
        for t in range(n)
        for k in range(length)
        for s, a in [(demos.states[t, k], demos.actions[t, k])]
    ]
    order = np.random.default_rng(0).permutation(len(rows))
    body = "\n".join(rows[i] for i in order)
    (tmp_path / "d.csv").write_text("state,action,trajectory,step,subject\n" + body + "\n")
    back = Demonstrations.load(tmp_path / "d.csv")
    np.testing.assert_array_equal(back.states, demos.states)
    np.testing.assert_array_equal(back.actions, demos.actions)


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("trajectory,step,state\n0,0,1\n", "lacks the column\\(s\\) \\['action'\\]"),
        ("trajectory,step,state,action\n0,0,1,0\n0,1,1,0\n1,0,2,1\n", "equal lengths"),
        ("trajectory,step,state,action\n0,0,1,0\n0,2,1,0\n", "steps must be 0..1"),
        ("trajectory,step,state,action\n0,0,1.5,0\n", "must hold integers"),
        ("trajectory,step,state,action\n", "no rows"),
    ],
)
def test_a_malformed_csv_names_the_problem(tmp_path, body, message) -> None:
    (tmp_path / "d.csv").write_text(body)
    with pytest.raises(ValueError, match=message):
        Demonstrations.load(tmp_path / "d.csv")
    with pytest.raises(ValueError, match="not found"):
        Demonstrations.load(tmp_path / "none.csv")
