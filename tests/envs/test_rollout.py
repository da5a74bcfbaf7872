"""The shared rollout loop: every transition of an episode, cuts, and the observer."""

from __future__ import annotations

import numpy as np

from gac.envs.dmc import make_env
from gac.envs.rollout import run_episode


def test_an_episode_records_every_step_and_the_observer_sees_each_time_step() -> None:
    env = make_env("mock", "reach", seed=0)
    seen = []
    episode = run_episode(env, lambda obs: np.ones(env.action_spec().shape), observe=seen.append)
    steps = len(episode.action)
    assert steps > 0 and len(episode.obs) == steps + 1 == len(seen)
    assert len(episode.reward) == len(episode.discount) == steps
    assert seen[0].first() and seen[-1].last()
    np.testing.assert_array_equal(episode.obs[-1], seen[-1].observation)
    assert episode.total_reward == sum(t.reward for t in seen[1:])


def test_max_steps_cuts_the_episode() -> None:
    env = make_env("mock", "reach", seed=0)
    episode = run_episode(env, lambda obs: np.zeros(env.action_spec().shape), max_steps=3)
    assert len(episode.action) == 3 and len(episode.obs) == 4
