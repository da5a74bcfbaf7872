"""GCL: the importance-weighted Eq. 8 step is the analytic gradient of its surrogate, and raises
the expert-learner reward gap on a fixed batch."""

from __future__ import annotations

import math

import numpy as np
import torch

from gac.algos.gcl import GCL
from gac.algos.imitation import policy_log_prob
from tests.conftest import SAC_SMALL, random_replay
from tests.workspaces.imitation_demos import reach_demonstrations


def test_gcl_step_is_the_weighted_eq8_gradient_and_widens_the_gap() -> None:
    demos = reach_demonstrations(2)
    agent = GCL([2], 1, demos, sac=SAC_SMALL, reward_lr=1e-3, expert_batch_size=100, seed=0)
    learner = random_replay(128).sample(128, np.random.default_rng(0))
    expert = demos.batch()

    def weighted_gap() -> torch.Tensor:  # the surrogate whose gradient is Eq. 8
        r_learner = agent.reward_net(learner.obs, learner.action)
        with torch.no_grad():
            log_w = r_learner - policy_log_prob(agent.sac, learner.obs, learner.action)[:, 0]
            w = torch.softmax(log_w, 0)
        return agent.reward_net(expert.obs, expert.action).mean() - (w * r_learner).sum()

    # one step by hand with the same Adam: the agent's step must match it exactly
    params = list(agent.reward_net.parameters())
    start = [p.detach().clone() for p in params]
    grads = torch.autograd.grad(weighted_gap(), params)
    opt = torch.optim.Adam([torch.nn.Parameter(p.clone()) for p in start], lr=1e-3)
    for q, g in zip(opt.param_groups[0]["params"], grads, strict=True):
        q.grad = -g
    opt.step()
    state = agent.rng.bit_generator.state
    agent.expert_batch_for = lambda b: expert  # type: ignore[method-assign]
    agent.update_reward(learner, 0)
    agent.rng.bit_generator.state = state
    for p, q in zip(params, opt.param_groups[0]["params"], strict=True):
        torch.testing.assert_close(p.detach(), q.detach(), rtol=1e-5, atol=1e-6)

    with torch.no_grad():
        before = weighted_gap().item()
    for step in range(1, 100):
        metrics = agent.update_reward(learner, step)
    assert all(math.isfinite(v) for v in metrics.values())
    with torch.no_grad():
        assert weighted_gap().item() > before + 0.1
    assert 1.0 <= metrics["train/importance_ess"] <= 128.0
