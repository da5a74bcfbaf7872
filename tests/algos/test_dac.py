"""DAC: the discriminator step lowers its loss on a fixed expert/learner batch; GP; reward."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from gac.algos.dac import DAC
from gac.nn.losses import discriminator_loss
from tests.conftest import SAC_SMALL, random_replay
from tests.workspaces.imitation_demos import reach_demonstrations


def test_dac_discriminator_learns_and_rewards_expert_actions() -> None:
    demos = reach_demonstrations(2)
    agent = DAC([2], 1, demos, sac=SAC_SMALL, reward_lr=3e-3, seed=0)
    assert agent.gradient_penalty == 10.0
    learner = random_replay(128).sample(128, np.random.default_rng(0))
    expert = demos.batch()

    def loss() -> float:
        with torch.no_grad():
            return discriminator_loss(agent.logits(expert), agent.logits(learner)).item()

    before = loss()
    for step in range(200):
        metrics = agent.update_reward(learner, step)
    assert all(math.isfinite(v) for v in metrics.values())
    assert {"train/gradient_penalty", "train/discriminator_loss"} <= metrics.keys()
    # BCE, log 4 = 1.39 at chance; the penalty (10) keeps the logit 1-Lipschitz, so it falls
    # slowly (1.41 -> ~1.26 here; without the penalty it reaches ~0.6 in the same steps)
    assert loss() < before - 0.1
    # the policy reward (log D - log(1 - D)) is higher on expert than on random transitions
    r_expert = agent.policy_reward(expert.obs, expert.action, expert.next_obs).mean()
    r_learner = agent.policy_reward(learner.obs, learner.action, learner.next_obs).mean()
    assert r_expert > r_learner + 0.2


def test_dac_rejects_a_sigmoid_discriminator() -> None:
    with pytest.raises(ValueError, match="reward_sigmoid must be false"):
        DAC([2], 1, reach_demonstrations(1), sac=SAC_SMALL, reward_sigmoid=True)
