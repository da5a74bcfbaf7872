"""GAC's learned-reward schedule (gac.algos.gac.GAC; DAC, AIRL and GCL keep a constant lr):
the reward's lr (constant or linear decay), freezing it after `reward_update_until_step`, and
g_psi-only warm-up updates; and ScoreLearner's target-mixing cadence."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from gac.algos.gac import GAC
from gac.score.learner import ScoreLearner
from tests.conftest import SAC_SMALL, SCORE, random_replay
from tests.workspaces.imitation_demos import reach_demonstrations


def _vector(module: torch.nn.Module) -> torch.Tensor:
    return torch.nn.utils.parameters_to_vector(module.parameters()).detach().clone()


def _agent(**kwargs) -> GAC:
    return GAC([2], 1, reach_demonstrations(1), sac=SAC_SMALL, score=SCORE, **kwargs)


def test_linear_decay_reaches_zero_and_the_reward_is_frozen_after_it() -> None:
    agent = _agent(reward_lr=1e-2, reward_update_until_step=100, reward_lr_decay="linear")
    assert agent.reward_lr_at(0) == pytest.approx(1e-2)
    assert agent.reward_lr_at(25) == pytest.approx(7.5e-3)
    assert agent.reward_lr_at(100) == 0.0 and agent.reward_lr_at(500) == 0.0
    batch = random_replay(64).sample(64, np.random.default_rng(0))
    metrics = agent.update(batch, 40)
    assert metrics["train/reward_lr"] == pytest.approx(6e-3)
    assert agent.reward_opt.param_groups[0]["lr"] == pytest.approx(6e-3)
    before = _vector(agent.reward_net)
    for step in (100, 120, 140):  # reward steps due (every 1) but frozen
        agent.update(batch, step)
    torch.testing.assert_close(_vector(agent.reward_net), before, rtol=0, atol=0)


def test_constant_schedule_stops_at_until_step() -> None:
    agent = _agent(reward_lr=1e-2, reward_update_until_step=60)
    assert agent.reward_lr_at(59) == pytest.approx(1e-2) and agent.reward_lr_at(60) == 0.0
    batch = random_replay(64).sample(64, np.random.default_rng(0))
    before = _vector(agent.reward_net)
    agent.update(batch, 40)
    assert not torch.equal(_vector(agent.reward_net), before)


def test_warmup_updates_train_only_the_q_gradients() -> None:
    agent = _agent(reward_lr=1e-2, warmup_updates=3)
    batch = random_replay(64).sample(64, np.random.default_rng(0))
    reward, critic = _vector(agent.reward_net), _vector(agent.sac.critic)
    g = _vector(agent.learners[0].q_gradient_net)
    for step in range(3):
        agent.update(batch, step * 20)
    assert torch.equal(_vector(agent.reward_net), reward)  # no reward step
    assert torch.equal(_vector(agent.sac.critic), critic)  # no SAC step
    assert not torch.equal(_vector(agent.learners[0].q_gradient_net), g)  # g_psi trained
    agent.update(batch, 60)  # the 4th update: everything
    assert not torch.equal(_vector(agent.reward_net), reward)
    assert not torch.equal(_vector(agent.sac.critic), critic)
    state = agent.state_dict()
    other = _agent(reward_lr=1e-2, warmup_updates=3)
    other.load_state_dict(state)
    assert other.num_updates == 4


def test_schedule_options_are_checked() -> None:
    with pytest.raises(ValueError, match="reward_lr_decay must be"):
        _agent(reward_lr_decay="cosine")
    with pytest.raises(ValueError, match="needs reward_update_until_step"):
        _agent(reward_lr_decay="linear")
    with pytest.raises(ValueError, match="warmup_updates"):
        _agent(warmup_updates=-1)


def test_target_mixing_runs_every_k_eq4_steps() -> None:
    learner = ScoreLearner(2, 1, 3, 0.9, hidden_dim=8, use_score_net=False, alpha_g=0.5,
                           target_update_every=2)  # fmt: skip
    rng = np.random.default_rng(0)
    batch = random_replay(16).sample(16, rng)
    grad = torch.randn(16, 3)
    target0 = _vector(learner.q_gradient_target)
    learner.update_q_gradient(batch, batch.action, grad)
    assert torch.equal(_vector(learner.q_gradient_target), target0)  # 1st step: no mixing
    learner.update_q_gradient(batch, batch.action, grad)
    mixed = 0.5 * target0 + 0.5 * _vector(learner.q_gradient_net)
    torch.testing.assert_close(_vector(learner.q_gradient_target), mixed)
    with pytest.raises(ValueError, match="target_update_every"):
        ScoreLearner(2, 1, 3, 0.9, target_update_every=0)
