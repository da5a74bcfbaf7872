"""The imitation losses (gac.nn.losses) against closed forms and autograd, and the shared base
(gac.algos.imitation): the reward step, the update skeleton, reward files, checkpoints, errors."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import torch
from torch.distributions import Normal, TanhTransform, TransformedDistribution

from gac.algos.gcl import GCL
from gac.algos.imitation import policy_log_prob
from gac.algos.reward_file import export_reward, load_reward_file
from gac.errors import UserError
from gac.nn.losses import (
    airl_f,
    airl_logit,
    discriminator_loss,
    gradient_penalty,
    maxent_irl_direction,
    self_normalized_weights,
    squashed_gaussian_log_prob,
)
from gac.run.checkpoint import save_checkpoint
from gac.score.networks import RewardMLP
from gac.score.reward_grad import per_sample_reward_grad
from tests.conftest import SAC_SMALL, random_replay
from tests.workspaces.imitation_demos import reach_demonstrations


# ----- losses ---------------------------------------------------------------------------------
def test_squashed_gaussian_log_prob_matches_torch_distributions() -> None:
    gen = torch.Generator().manual_seed(0)
    mu, log_std = torch.randn(64, 3, generator=gen), torch.randn(64, 3, generator=gen) * 0.5
    action = torch.rand(64, 3, generator=gen) * 1.8 - 0.9
    dist = TransformedDistribution(Normal(mu, log_std.exp()), [TanhTransform()])
    expected = dist.log_prob(action).sum(-1, keepdim=True)
    torch.testing.assert_close(
        squashed_gaussian_log_prob(mu, log_std, action), expected, rtol=1e-4, atol=1e-4
    )
    with pytest.raises(ValueError, match="must all be"):
        squashed_gaussian_log_prob(mu, log_std, action[:, :2])


def test_discriminator_loss_closed_form() -> None:
    e, lrn = torch.tensor([[2.0], [0.0]]), torch.tensor([[-1.0], [3.0]])
    sig = torch.sigmoid
    expected = -(torch.log(sig(e)).mean() + torch.log(1 - sig(lrn)).mean())
    torch.testing.assert_close(discriminator_loss(e, lrn), expected)


def test_gradient_penalty_of_a_linear_logit_is_exact() -> None:
    w = torch.tensor([[3.0], [4.0]])  # ||w|| = 5 -> penalty (5 - 1)^2 = 16 at every input
    x = torch.randn(10, 2, requires_grad=True)
    assert gradient_penalty(x, x @ w).item() == pytest.approx(16.0, rel=1e-6)


def test_airl_discriminator_is_sigmoid_of_the_logit() -> None:
    f, log_pi = torch.tensor([[0.3], [-1.2]]), torch.tensor([[-0.5], [0.7]])
    d = f.exp() / (f.exp() + log_pi.exp())
    torch.testing.assert_close(torch.sigmoid(airl_logit(f, log_pi)), d)
    g, h, next_h = torch.ones(2, 1), torch.tensor([[1.0], [2.0]]), torch.tensor([[3.0], [5.0]])
    torch.testing.assert_close(
        airl_f(g, h, next_h, torch.full((2, 1), 0.9)), torch.tensor([[2.7], [3.5]])
    )


def test_maxent_irl_direction_equals_autograd_of_the_eq8_surrogate() -> None:
    """mean_E grad r - sum_L w grad r (per-sample Jacobians) == d/dtheta of the scalar form."""
    torch.manual_seed(0)
    net = RewardMLP(3, 2, hidden_dim=8)
    xe, ae, xl, al = torch.randn(5, 3), torch.randn(5, 2), torch.randn(7, 3), torch.randn(7, 2)
    w = self_normalized_weights(torch.randn(7))
    assert w.sum().item() == pytest.approx(1.0)
    direction = maxent_irl_direction(
        per_sample_reward_grad(net, xe, ae), per_sample_reward_grad(net, xl, al), w
    )
    objective = net(xe, ae).mean() - (w * net(xl, al)).sum()
    expected = torch.cat([g.flatten() for g in torch.autograd.grad(objective, net.parameters())])
    torch.testing.assert_close(direction, expected, rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="weights must be"):
        maxent_irl_direction(torch.zeros(2, 4), torch.zeros(3, 4), torch.ones(2))


# ----- the base -------------------------------------------------------------------------------
def test_ascend_reward_takes_one_adam_step_up_the_direction() -> None:
    agent = GCL([2], 1, reach_demonstrations(1), sac=SAC_SMALL, reward_lr=1e-2, seed=0)
    before = torch.nn.utils.parameters_to_vector(agent.reward_net.parameters()).clone()
    direction = torch.linspace(-1.0, 1.0, before.numel())
    direction[direction.abs() < 1e-3] = 0.5
    agent.ascend_reward(direction)
    after = torch.nn.utils.parameters_to_vector(agent.reward_net.parameters())
    # Adam's first step is lr * sign(gradient): up the direction, by 0.01 per coordinate
    torch.testing.assert_close(after - before, 1e-2 * direction.sign(), rtol=1e-4, atol=1e-6)
    with pytest.raises(ValueError, match="direction must be"):
        agent.ascend_reward(torch.zeros(3))


def test_update_skeleton_cadence_and_repeated_reward_metrics() -> None:
    agent = GCL([2], 1, reach_demonstrations(1), sac=SAC_SMALL, reward_update_every_steps=3)
    replay, rng = random_replay(), np.random.default_rng(0)
    calls = []
    original = agent.update_reward
    agent.update_reward = lambda b, s: calls.append(s) or original(b, s)  # type: ignore
    for step in range(7):
        metrics = agent.update(replay.sample(32, rng), step)
    assert calls == [0, 3, 6]
    assert "train/reward_expert" in metrics and "train/critic_loss" in metrics
    assert all(math.isfinite(v) for v in metrics.values())
    # SAC's critic target uses the learned reward, not the batch's env reward (0 here)
    assert metrics["train/batch_reward"] > 0.0  # a sigmoid reward is positive


def test_reward_file_round_trip_and_export(tmp_path: Path) -> None:
    agent = GCL([2], 1, reach_demonstrations(1), sac=SAC_SMALL, seed=3)
    net = load_reward_file(agent.save_reward(tmp_path / "reward.pt"))
    x, a = torch.randn(4, 2), torch.rand(4, 1)
    torch.testing.assert_close(net(x, a), agent.reward_net(x, a))
    save_checkpoint(tmp_path / "run" / "checkpoints" / "final.pt", {"agent": agent.state_dict()})
    exported = load_reward_file(export_reward(tmp_path / "run"))
    torch.testing.assert_close(exported(x, a), agent.reward_net(x, a))
    save_checkpoint(tmp_path / "bad.pt", {"x": 1})
    with pytest.raises(UserError, match="not a gac learned-reward file"):
        load_reward_file(tmp_path / "bad.pt")


def test_state_dict_round_trip_gives_identical_updates() -> None:
    demos = reach_demonstrations(1)
    a = GCL([2], 1, demos, sac=SAC_SMALL, seed=1)
    replay, rng = random_replay(), np.random.default_rng(0)
    batches = [replay.sample(32, rng) for _ in range(4)]
    a.update(batches[0], 0)
    b = GCL([2], 1, demos, sac=SAC_SMALL, seed=99)
    b.load_state_dict(copy.deepcopy(a.state_dict()))  # (optimizer states alias otherwise)
    for step, batch in enumerate(batches[1:], start=1):
        assert a.update(batch, step) == b.update(batch, step)
    obs = np.array([0.1, -0.3], np.float32)
    np.testing.assert_array_equal(a.act(obs, False), b.act(obs, False))


def test_policy_log_prob_is_sacs_density_of_its_own_samples() -> None:
    from gac.algos.sac import squashed_gaussian_sample

    agent = GCL([2], 1, reach_demonstrations(1), sac=SAC_SMALL)
    obs = torch.randn(16, 2)
    mu, log_std = agent.sac.actor(obs)
    action, log_prob = squashed_gaussian_sample(mu, log_std, torch.Generator().manual_seed(0))
    with torch.no_grad():
        torch.testing.assert_close(
            policy_log_prob(agent.sac, obs, action), log_prob, rtol=1e-3, atol=1e-3
        )


def test_bad_inputs_raise_clear_errors() -> None:
    demos = reach_demonstrations(1)
    with pytest.raises(ValueError, match=r"demonstrations have obs \(2,\), env has \(9, 84, 84\)"):
        GCL([9, 84, 84], 1, demos, sac=SAC_SMALL)  # state demos for a pixel env
    with pytest.raises(ValueError, match="obs_shape must be"):
        GCL([2, 3], 1, demos, sac=SAC_SMALL)
    with pytest.raises(ValueError, match="needs Demonstrations"):
        GCL([2], 1, "demos.pt", sac=SAC_SMALL)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="reward_update_every_steps"):
        GCL([2], 1, demos, sac=SAC_SMALL, reward_update_every_steps=0)
    with pytest.raises(ValueError, match="demonstrations have obs"):
        GCL([3], 1, demos, sac=SAC_SMALL)
    with pytest.raises(ValueError, match="not inside `sac:`"):
        GCL([2], 1, demos, sac={"seed": 1})
