"""SAC: the maths (squashed-Gaussian log-prob, soft target), updates, reward_fn, save-load."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import torch
from torch import distributions as D

from gac.algos.sac import SAC, soft_q_target, squashed_gaussian_sample
from gac.data.batches import TransitionBatch


def _batch(batch_size: int = 64, obs_dim: int = 4, action_dim: int = 2, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    return TransitionBatch(
        obs=torch.randn(batch_size, obs_dim, generator=g),
        action=torch.rand(batch_size, action_dim, generator=g) * 2 - 1,
        reward=torch.rand(batch_size, 1, generator=g),
        next_obs=torch.randn(batch_size, obs_dim, generator=g),
        discount=torch.ones(batch_size, 1),
    )


def test_squashed_gaussian_log_prob_matches_torch_distributions() -> None:
    torch.manual_seed(0)
    mu, log_std = torch.randn(256, 3), torch.randn(256, 3).clamp(-2, 1)
    action, log_prob = squashed_gaussian_sample(mu, log_std, torch.Generator().manual_seed(1))
    assert action.shape == (256, 3) and log_prob.shape == (256, 1)
    assert action.abs().max() <= 1.0
    # the same pre-tanh sample u, scored by torch's Normal and TanhTransform (float64)
    eps = torch.randn(mu.shape, generator=torch.Generator().manual_seed(1))
    u = (mu + log_std.exp() * eps).double()
    normal = D.Normal(mu.double(), log_std.exp().double())
    tanh = D.TanhTransform()
    expected = (normal.log_prob(u) - tanh.log_abs_det_jacobian(u, torch.tanh(u))).sum(-1)
    torch.testing.assert_close(log_prob.squeeze(-1).double(), expected, atol=1e-4, rtol=1e-5)
    torch.testing.assert_close(action.double(), torch.tanh(u), atol=1e-6, rtol=0)


def test_soft_q_target_closed_form() -> None:
    reward = torch.tensor([[1.0], [2.0]])
    discount = torch.tensor([[1.0], [0.0]])  # second row: a true terminal
    q1, q2 = torch.tensor([[3.0], [5.0]]), torch.tensor([[4.0], [1.0]])
    log_prob = torch.tensor([[-1.0], [2.0]])
    target = soft_q_target(reward, discount, 0.9, q1, q2, log_prob, torch.tensor(0.5))
    # row 0: 1 + 0.9 * (min(3, 4) - 0.5 * -1) = 1 + 0.9 * 3.5; row 1: terminal, just r.
    torch.testing.assert_close(target, torch.tensor([[1.0 + 0.9 * 3.5], [2.0]]))


def test_critic_updates_lower_the_critic_loss_on_a_fixed_batch() -> None:
    batch = _batch()
    batch = batch._replace(reward=0.5 * (batch.obs[:, :1] + batch.action[:, :1]))
    # bootstrapped target (noisy: sampled next actions): the loss falls by 4x
    agent = SAC((4,), 2, hidden_dim=64, lr=1e-3, seed=0)
    first = agent.update_critic(batch)["train/critic_loss"]
    for _ in range(100):
        last = agent.update_critic(batch)["train/critic_loss"]
    assert last < 0.25 * first, (first, last)
    # terminal batch: the target is exactly the (linear) reward, so the loss falls by 50x
    agent = SAC((4,), 2, hidden_dim=64, lr=1e-3, seed=0)
    batch = batch._replace(discount=torch.zeros_like(batch.discount))
    first = agent.update_critic(batch)["train/critic_loss"]
    for _ in range(100):
        last = agent.update_critic(batch)["train/critic_loss"]
    assert last < 0.02 * first, (first, last)


def test_update_runs_every_step_and_target_moves_on_its_cadence() -> None:
    agent = SAC((4,), 2, hidden_dim=32, target_update_every_steps=2, seed=0)
    batch = _batch()
    target_before = [p.clone() for p in agent.critic_target.parameters()]
    metrics = agent.update(batch, step=1)  # odd step: no target update
    assert {"train/critic_loss", "train/actor_loss", "train/alpha"} <= set(metrics)
    assert all(
        torch.equal(a, b)
        for a, b in zip(target_before, agent.critic_target.parameters(), strict=True)
    )
    agent.update(batch, step=2)
    moved = [
        (a - b).abs().max()
        for a, b in zip(target_before, agent.critic_target.parameters(), strict=True)
    ]
    assert max(moved) > 0


def test_polyak_update_is_exact() -> None:
    agent = SAC((3,), 1, hidden_dim=8, tau=0.25, seed=0)
    with torch.no_grad():
        for p in agent.critic.parameters():
            p.fill_(1.0)
        for p in agent.critic_target.parameters():
            p.fill_(0.0)
    agent.update_target()
    for p in agent.critic_target.parameters():
        torch.testing.assert_close(p, torch.full_like(p, 0.25))


def test_reward_fn_replaces_the_environment_reward() -> None:
    agent = SAC((4,), 2, hidden_dim=32, seed=0)
    batch = _batch()
    assert agent.update_critic(batch)["train/batch_reward"] == pytest.approx(
        float(batch.reward.mean())
    )
    agent.reward_fn = lambda obs, action, next_obs: torch.full((obs.shape[0], 1), 5.0)
    assert agent.update_critic(batch)["train/batch_reward"] == pytest.approx(5.0)
    agent.reward_fn = lambda obs, action, next_obs: torch.zeros(obs.shape[0])
    with pytest.raises(ValueError, match="reward_fn returned shape"):
        agent.update_critic(batch)


def test_temperature_starts_at_init_temperature_and_actor_raises_q() -> None:
    agent = SAC((4,), 2, hidden_dim=32, init_temperature=0.1, seed=0)
    assert float(agent.alpha.detach()) == pytest.approx(0.1)
    assert agent.target_entropy == -2.0
    batch = _batch()
    for _ in range(50):
        agent.update_critic(batch)
    first = agent.update_actor_and_temperature(batch.obs)["train/actor_loss"]
    for _ in range(50):
        last = agent.update_actor_and_temperature(batch.obs)["train/actor_loss"]
    assert last < first


def test_a_fixed_temperature_stays_at_init_temperature_while_a_learned_one_moves() -> None:
    batch = _batch()
    learned = SAC((4,), 2, hidden_dim=32, init_temperature=0.1, seed=0)
    fixed = SAC((4,), 2, hidden_dim=32, init_temperature=0.1, learn_temperature=False, seed=0)
    first = [agent.update(batch, 1) for agent in (learned, fixed)]
    # one step at the same alpha: the actor and critic steps are the same, only alpha differs
    assert first[0]["train/actor_loss"] == first[1]["train/actor_loss"]
    torch.testing.assert_close(learned.actor.state_dict(), fixed.actor.state_dict())
    for step in range(2, 21):
        learned.update(batch, step)
        metrics = fixed.update(batch, step)
    assert float(fixed.alpha.detach()) == pytest.approx(0.1, abs=1e-7)
    assert metrics["train/alpha"] == pytest.approx(0.1, abs=1e-7)
    assert "train/alpha_loss" in metrics  # still logged
    assert abs(float(learned.alpha.detach()) - 0.1) > 1e-4


def test_same_seed_same_actions_and_save_load_round_trip() -> None:
    a, b = SAC((4,), 2, hidden_dim=32, seed=3), SAC((4,), 2, hidden_dim=32, seed=3)
    obs = np.linspace(-1, 1, 4).astype(np.float32)
    np.testing.assert_array_equal(a.act(obs, eval_mode=False), b.act(obs, eval_mode=False))
    batch = _batch()
    for step in range(1, 6):
        a.update(batch, step)
    c = SAC((4,), 2, hidden_dim=32, seed=99)
    # deepcopy, as a checkpoint file would: torch optimizers alias loaded state tensors
    c.load_state_dict(copy.deepcopy(a.state_dict()))
    np.testing.assert_array_equal(a.act(obs, eval_mode=True), c.act(obs, eval_mode=True))
    np.testing.assert_array_equal(a.act(obs, eval_mode=False), c.act(obs, eval_mode=False))
    # optimizer state came along too: the next update is identical
    ma, mc = a.update(batch, 6), c.update(batch, 6)
    assert ma == mc


def test_pixel_observations_use_an_encoder() -> None:
    agent = SAC((9, 84, 84), 1, hidden_dim=32, seed=0)
    obs = np.random.default_rng(0).integers(0, 256, size=(9, 84, 84), dtype=np.uint8)
    action = agent.act(obs, eval_mode=True)
    assert action.shape == (1,) and np.abs(action).max() <= 1.0
    g = torch.Generator().manual_seed(0)
    batch = TransitionBatch(
        obs=torch.randint(0, 256, (8, 9, 84, 84), generator=g).float(),
        action=torch.zeros(8, 1),
        reward=torch.ones(8, 1),
        next_obs=torch.randint(0, 256, (8, 9, 84, 84), generator=g).float(),
        discount=torch.ones(8, 1),
    )
    metrics = agent.update(batch, step=2)
    assert math.isfinite(metrics["train/critic_loss"])
    with pytest.raises(ValueError, match="obs_shape"):
        SAC((2, 3), 1)


def test_actor_steps_on_its_cadence_and_its_last_metrics_are_repeated_between() -> None:
    agent = SAC((4,), 2, hidden_dim=32, actor_update_every_steps=2, seed=0)
    actor_before = copy.deepcopy(agent.actor.state_dict())
    first = agent.update(_batch(), step=0)  # an actor step
    moved = copy.deepcopy(agent.actor.state_dict())
    assert any(not torch.equal(actor_before[k], moved[k]) for k in moved)
    second = agent.update(_batch(seed=1), step=1)  # critic only: the actor stays put
    assert all(torch.equal(moved[k], v) for k, v in agent.actor.state_dict().items())
    assert second["train/actor_loss"] == first["train/actor_loss"]
    assert second["train/critic_loss"] != first["train/critic_loss"]
