"""One episode of a policy in a dm_env environment: the rollout loop every command shares.

`run_episode(env, act)` resets `env` and steps it with `act(observation)` until the episode ends
(or `max_steps` agent steps), returning an `Episode`: the observations x_0 .. x_T, the actions
a_0 .. a_{T-1}, and the rewards and discounts of each step. `observe(time_step)` sees every time
step as it comes, the reset's included (video frames are rendered there). Evaluation, the
reward-quality replay, the reward probe, pixel demonstrations and videos all run through it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import dm_env
import numpy as np


class Episode(NamedTuple):
    """One episode: `obs` x_0 .. x_T (T + 1 entries), `action` a_0 .. a_{T-1}, `reward` and
    `discount` per step (T entries each); lists as the env returns them."""

    obs: list[Any]
    action: list[np.ndarray]
    reward: list[float]
    discount: list[float]

    @property
    def total_reward(self) -> float:
        """The episode's return (undiscounted sum of rewards)."""
        return float(np.sum(self.reward))


def run_episode(
    env: dm_env.Environment,
    act: Callable[[Any], np.ndarray],
    max_steps: int | None = None,
    observe: Callable[[dm_env.TimeStep], None] | None = None,
) -> Episode:
    """Reset `env` and act with `act(observation)` until the episode's last step, or until
    `max_steps` actions were taken (a cut, not a terminal); `observe(time_step)` is called on
    the reset's time step and after every step."""
    time_step = env.reset()
    if observe is not None:
        observe(time_step)
    episode = Episode([time_step.observation], [], [], [])
    while not time_step.last() and (max_steps is None or len(episode.action) < max_steps):
        action = act(time_step.observation)
        time_step = env.step(action)
        if observe is not None:
            observe(time_step)
        episode.action.append(action)
        episode.obs.append(time_step.observation)
        episode.reward.append(time_step.reward)
        episode.discount.append(time_step.discount)
    return episode
