"""Scripted expert demonstrations of the mock reach task (env=mock_reach), for imitation tests.

The expert moves straight to the goal: a = clip((g - x) / 0.25, -1, 1), which reaches it in at
most 8 of the 50 steps and stays there (return ~47 of 50; a random policy gets ~25).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from gac.data.demos import Demonstrations, save_demonstrations
from gac.envs.dmc import make_env


def expert_action(obs: np.ndarray) -> np.ndarray:
    """The scripted expert's action `[1]` at obs = [x, g]."""
    return np.clip([(obs[1] - obs[0]) / 0.25], -1.0, 1.0).astype(np.float32)


def reach_demonstrations(num_episodes: int = 2, seed: int = 0) -> Demonstrations:
    """`num_episodes` 50-step expert episodes of mock_reach."""
    env = make_env("mock", "reach", seed=seed)
    obs, action, reward, next_obs, lengths, returns = [], [], [], [], [], []
    for _ in range(num_episodes):
        time_step = env.reset()
        total, n = 0.0, 0
        while not time_step.last():
            x = time_step.observation
            a = expert_action(x)
            time_step = env.step(a)
            obs.append(x)
            action.append(a)
            reward.append(time_step.reward)
            next_obs.append(time_step.observation)
            total += time_step.reward
            n += 1
        lengths.append(n)
        returns.append(total)
    next_action = [expert_action(x) for x in next_obs]
    return Demonstrations(
        env_name="mock_reach",
        obs=torch.as_tensor(np.stack(obs)),
        action=torch.as_tensor(np.stack(action)),
        reward=torch.as_tensor(reward, dtype=torch.float32),
        next_obs=torch.as_tensor(np.stack(next_obs)),
        next_action=torch.as_tensor(np.stack(next_action)),
        discount=torch.ones(len(reward)),
        episode_lengths=torch.tensor(lengths),
        episode_returns=torch.tensor(returns, dtype=torch.float64),
        metadata={"source": "scripted reach expert"},
    )


def save_reach_demonstrations(path: Path, num_episodes: int = 2, seed: int = 0) -> Path:
    return save_demonstrations(path, reach_demonstrations(num_episodes, seed))
