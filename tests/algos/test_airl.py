"""AIRL: f = g + gamma h' - h, D = exp f / (exp f + pi); the step lowers its loss."""

from __future__ import annotations

import math

import numpy as np
import torch

from gac.algos.airl import AIRL
from gac.algos.imitation import policy_log_prob, policy_sample
from gac.nn.losses import discriminator_loss
from tests.conftest import SAC_SMALL, random_replay
from tests.workspaces.imitation_demos import reach_demonstrations


def test_airl_logit_is_f_minus_log_pi_and_its_loss_falls() -> None:
    demos = reach_demonstrations(2)
    agent = AIRL([2], 1, demos, sac=SAC_SMALL, reward_lr=3e-3, seed=0)
    learner = random_replay(128).sample(128, np.random.default_rng(0))
    # the learner's own actions (as in its recent replay), so log pi is moderate
    learner = learner._replace(action=policy_sample(agent.sac, learner.obs))
    expert = demos.batch()
    with torch.no_grad():  # the logit by hand
        g = agent.reward_net(learner.obs, learner.action).unsqueeze(-1)
        h, next_h = agent.shaping_net(learner.obs), agent.shaping_net(learner.next_obs)
        f = g + 0.99 * learner.discount * next_h - h
        expected = f - policy_log_prob(agent.sac, learner.obs, learner.action)
        torch.testing.assert_close(agent.logits(learner), expected)
        torch.testing.assert_close(
            agent.policy_reward(learner.obs, learner.action, learner.next_obs), f
        )

    def loss() -> float:
        with torch.no_grad():
            return discriminator_loss(agent.logits(expert), agent.logits(learner)).item()

    def snapshot() -> dict[str, list[torch.Tensor]]:
        return {
            name: [p.detach().clone() for p in net.parameters()]
            for name, net in (("g", agent.reward_net), ("h", agent.shaping_net))
        }

    def moved(old: dict[str, list[torch.Tensor]]) -> dict[str, list[bool]]:
        new = snapshot()
        return {
            k: [not torch.equal(a, b) for a, b in zip(old[k], new[k], strict=True)] for k in old
        }

    before, start = loss(), snapshot()
    agent.update_reward(learner, 0)
    # one reward update moves both g and h (not only the reward network)
    first = moved(start)
    assert any(first["g"]) and any(first["h"]), first
    for step in range(1, 150):
        metrics = agent.update_reward(learner, step)
    assert all(math.isfinite(v) for v in metrics.values())
    assert loss() < before - 0.3  # BCE
    # after training every weight and bias of both g and h has changed
    assert all(all(v) for v in moved(start).values()), moved(start)
