"""Shipped experts (gac/experts/<env>/): every file loads, matches its env's specs, records the
returns it holds, and its actor reproduces its own demonstrations; imitation runs without
demos= use them; on DMC envs algo=gac defaults to score=learned."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from gac.data.demos import load_demonstrations
from gac.envs.dmc import action_dim, make_env, obs_shape
from gac.errors import UserError
from gac.experts import (
    expert_info,
    load_expert_policy,
    shipped_demonstrations,
    shipped_envs,
)
from tests.conftest import compose_train

SHIPPED = ["cartpole_swingup", "ball_in_cup_catch", "walker_walk", "cheetah_run"]


def test_the_four_tasks_ship_an_expert() -> None:
    assert set(SHIPPED) <= set(shipped_envs())


@pytest.mark.parametrize("env_name", SHIPPED)
def test_shipped_files_load_and_agree(env_name: str) -> None:
    cfg = compose_train([f"env={env_name}", "algo=sac"])
    env = make_env(cfg.env.domain, cfg.env.task, seed=0)
    demos = load_demonstrations(
        shipped_demonstrations(env_name),
        env_name=env_name,
        obs_shape=obs_shape(env),
        action_dim=action_dim(env),
    )
    info = expert_info(env_name)
    assert demos.num_episodes == 10 and info["env"] == env_name
    np.testing.assert_allclose(demos.episode_returns.numpy(), info["demo_returns"], rtol=1e-9)
    assert info["mean_demo_return"] == pytest.approx(float(demos.episode_returns.mean()))
    # the returns are the rewards the file holds, episode by episode
    sums = torch.stack([r.sum() for r in demos.reward.split(demos.episode_lengths.tolist())])
    np.testing.assert_allclose(sums.numpy(), demos.episode_returns.numpy(), rtol=1e-5)
    # the shipped actor is the policy that acted: it reproduces the demonstrated actions
    policy = load_expert_policy(env_name)
    idx = np.linspace(0, demos.num_transitions - 1, 50).astype(int)
    acted = np.stack([policy.act(demos.obs[i].numpy()) for i in idx])
    np.testing.assert_allclose(acted, demos.action[idx].numpy(), atol=1e-5)


def test_no_shipped_expert_is_a_clear_error() -> None:
    with pytest.raises(UserError, match="no shipped expert for 'fish_swim'"):
        expert_info("fish_swim")


def test_imitation_without_demos_uses_the_shipped_file(tmp_path, capsys) -> None:
    from gac.workspace import make_workspace

    cfg = compose_train(["env=cartpole_swingup", "algo=bc", "experiment=smoke"])
    ws = make_workspace(cfg, tmp_path)
    assert "using the shipped demonstrations" in capsys.readouterr().out
    assert ws.agent.demos.num_episodes == 10


@pytest.mark.parametrize(
    "overrides, score",
    [
        (["env=cartpole_swingup", "algo=gac"], "learned"),
        (["env=walker_walk_pixels", "algo=gac"], "learned"),
        (["env=cartpole_swingup", "algo=gac", "score=exact"], "exact"),
        (["env=gridworld", "algo=gac"], "exact"),
        (["env=kw_edu", "algo=gac"], "exact"),
    ],
)
def test_the_score_group_follows_the_env_family(overrides, score) -> None:
    assert compose_train(overrides).score.name == score
