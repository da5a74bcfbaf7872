"""Demonstration files: round trip, episode selection, and clear errors for bad files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from gac.data.demos import (
    Demonstrations,
    DemonstrationsError,
    load_demonstrations,
    save_demonstrations,
)


def _demos(lengths=(3, 2), obs_dim: int = 4, action_dim: int = 2) -> Demonstrations:
    n = sum(lengths)
    g = torch.Generator().manual_seed(0)
    reward = torch.rand(n, generator=g)
    returns, start = [], 0
    for length in lengths:
        returns.append(float(reward[start : start + length].sum()))
        start += length
    return Demonstrations(
        env_name="cartpole_swingup",
        obs=torch.randn(n, obs_dim, generator=g),
        action=torch.rand(n, action_dim, generator=g) * 2 - 1,
        reward=reward,
        next_obs=torch.randn(n, obs_dim, generator=g),
        next_action=torch.rand(n, action_dim, generator=g) * 2 - 1,
        discount=torch.ones(n),
        episode_lengths=torch.tensor(lengths),
        episode_returns=torch.tensor(returns, dtype=torch.float64),
        metadata={"action_repeat": 1},
    )


def test_round_trip_and_first_k(tmp_path: Path) -> None:
    demos = _demos()
    path = save_demonstrations(tmp_path / "demos.pt", demos)
    loaded = load_demonstrations(path, env_name="cartpole_swingup", obs_shape=(4,), action_dim=2)
    for field in Demonstrations._fields:
        a, b = getattr(demos, field), getattr(loaded, field)
        if isinstance(a, torch.Tensor):
            torch.testing.assert_close(a, b)
        else:
            assert a == b
    assert loaded.num_episodes == 2 and loaded.num_transitions == 5
    one = load_demonstrations(path, num_episodes=1)
    assert one.num_episodes == 1 and one.num_transitions == 3
    torch.testing.assert_close(one.obs, demos.obs[:3])
    batch = loaded.batch()
    assert batch.reward.shape == (5, 1) and batch.next_action.shape == (5, 2)
    sample = loaded.sample(7, np.random.default_rng(0))
    assert sample.obs.shape == (7, 4)


def test_mismatches_name_the_problem(tmp_path: Path) -> None:
    path = save_demonstrations(tmp_path / "demos.pt", _demos())
    with pytest.raises(DemonstrationsError, match="not 'walker_walk'"):
        load_demonstrations(path, env_name="walker_walk")
    with pytest.raises(DemonstrationsError, match=r"shape \(4,\), expected \(5,\)"):
        load_demonstrations(path, obs_shape=(5,))
    with pytest.raises(DemonstrationsError, match="2-dimensional actions, expected 6"):
        load_demonstrations(path, action_dim=6)
    with pytest.raises(DemonstrationsError, match="asked for 3 episodes; the file holds 2"):
        load_demonstrations(path, num_episodes=3)


def test_corrupt_and_foreign_files(tmp_path: Path) -> None:
    path = save_demonstrations(tmp_path / "demos.pt", _demos())
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(path.read_bytes()[:200])
    with pytest.raises(DemonstrationsError, match="truncated.pt is not a readable"):
        load_demonstrations(truncated)
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"not a torch file at all")
    with pytest.raises(DemonstrationsError, match="garbage.pt"):
        load_demonstrations(garbage)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(3)}, foreign)
    with pytest.raises(DemonstrationsError, match="not a gac demonstrations file"):
        load_demonstrations(foreign)
    with pytest.raises(DemonstrationsError, match="not found"):
        load_demonstrations(tmp_path / "missing.pt")


def test_schema_violations(tmp_path: Path) -> None:
    path = tmp_path / "bad.pt"
    state = {"format": "gac.demonstrations", "version": 1, **_demos()._asdict()}
    for change, message in [
        ({"version": 2}, "schema version 2"),
        ({"episode_lengths": torch.tensor([3, 3])}, "sum to 6, but there are 5"),
        ({"reward": torch.zeros(4)}, r"reward has shape \(4,\)"),
        ({"next_obs": torch.zeros(5, 3)}, "next_obs shape"),
        ({"action": torch.full((5, 2), float("nan"))}, "non-finite"),
    ]:
        torch.save({**state, **change}, path)
        with pytest.raises(DemonstrationsError, match=message):
            load_demonstrations(path)
    torch.save({k: v for k, v in state.items() if k != "next_action"}, path)
    with pytest.raises(DemonstrationsError, match="missing field.*next_action"):
        load_demonstrations(path)
    with pytest.raises(DemonstrationsError, match="env_name"):
        save_demonstrations(path, _demos()._replace(env_name=""))


def test_random_selection_draws_k_whole_episodes_by_seed(tmp_path: Path) -> None:
    """demo_selection=random (the authors' per-seed draw): k distinct whole episodes in file
    order, the same for a seed, others for other seeds; first is the file's first k."""
    demos = _demos(lengths=(3, 2, 4, 1, 5, 2))
    path = save_demonstrations(tmp_path / "demos.pt", demos)
    ends = torch.cumsum(demos.episode_lengths, 0)
    starts = ends - demos.episode_lengths
    draws = set()
    for seed in range(8):
        chosen = load_demonstrations(path, num_episodes=3, selection="random", seed=seed)
        again = load_demonstrations(path, num_episodes=3, selection="random", seed=seed)
        torch.testing.assert_close(chosen.obs, again.obs)
        assert chosen.num_episodes == 3
        # each chosen episode is one of the file's, whole, with its own return
        which, row = [], 0
        for length, ret in zip(chosen.episode_lengths, chosen.episode_returns, strict=True):
            i = next(
                j
                for j in range(demos.num_episodes)
                if demos.episode_lengths[j] == length
                and torch.equal(demos.obs[starts[j] : ends[j]], chosen.obs[row : row + length])
            )
            assert float(demos.episode_returns[i]) == float(ret)
            which.append(i)
            row += int(length)
        assert which == sorted(set(which))
        draws.add(tuple(which))
    assert len(draws) > 1
    first = load_demonstrations(path, num_episodes=3, selection="first", seed=5)
    torch.testing.assert_close(first.obs, demos.first(3).obs)
    with pytest.raises(DemonstrationsError, match="demo_selection must be one of"):
        load_demonstrations(path, num_episodes=3, selection="best")
