"""How well a learned reward r_theta(x, a) ranks the true one: Pearson correlations logged at
every DMC evaluation (`eval/reward_corr_replay`, `eval/reward_corr_demos`).

Diagnostics of reward recovery: a policy needs only the reward's ranking up to shaping, so a
correlation of 1 is sufficient, not necessary. Rewards are scored `chunk` rows at a time (pixels:
500 stacks are 127 MB as float), without grad; an undefined correlation (a constant reward) is
None, so the metrics say null rather than tripping the divergence check.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from gac.data.demos import Demonstrations
from gac.data.frame_replay import FrameStackReplay
from gac.data.replay import ReplayBuffer
from gac.report.stats import correlation


def defined(value: float) -> float | None:
    """`value`, or None where it is undefined (NaN: a constant reward has no correlation), so
    the metrics say null rather than tripping the divergence check."""
    return None if math.isnan(value) else value


def reward_correlation(
    reward: nn.Module,
    replay: ReplayBuffer | FrameStackReplay,
    device: torch.device,
    seed: int,
    num: int = 10_000,
    chunk: int = 500,
) -> float | None:
    """Pearson correlation of `reward(obs, action) -> [B]` with the true reward on `num` replay
    transitions (every policy the run has had), drawn by a generator of its own seeded by
    `seed`, so training is unaffected."""
    rng = np.random.default_rng(seed)
    learned, true = [], []
    for start in range(0, min(num, len(replay)), chunk):
        n = min(chunk, min(num, len(replay)) - start)
        batch = replay.sample(n, rng, device)
        with torch.no_grad():
            learned.append(reward(batch.obs, batch.action).flatten().double().cpu())
        true.append(batch.reward.flatten().double())
    return defined(correlation(torch.cat(learned).numpy(), torch.cat(true).cpu().numpy()))


def demos_reward_correlation(
    reward: nn.Module, demos: Demonstrations, device: torch.device, chunk: int = 500
) -> float | None:
    """Pearson correlation of `reward(obs, action) -> [B]` with the true reward recorded in the
    demonstrations it was learned from (every step of every episode kept): how well the reward
    ranks the expert's own steps."""
    learned = []
    for start in range(0, demos.obs.shape[0], chunk):
        obs = demos.obs[start : start + chunk].float().to(device)
        action = demos.action[start : start + chunk].to(device)
        with torch.no_grad():
            learned.append(reward(obs, action).flatten().double().cpu())
    return defined(correlation(torch.cat(learned).numpy(), demos.reward.flatten().double().numpy()))
