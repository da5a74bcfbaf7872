"""Monte Carlo Q-gradients: against autograd of the discounted return, and the agreement metrics."""

from __future__ import annotations

import pytest
import torch

from gac.score.monte_carlo import (
    direction_agreement,
    discounted_grad_sum,
    monte_carlo_q_gradients,
)
from gac.score.networks import RewardMLP


def test_monte_carlo_q_gradients_equal_autograd_of_each_discounted_tail() -> None:
    torch.manual_seed(0)
    net = RewardMLP(3, 2, hidden_dim=8)
    obs, action, gamma = torch.randn(7, 3), torch.rand(7, 2) * 2 - 1, 0.9
    mc = monte_carlo_q_gradients(net, obs, action, gamma)
    for t in (0, 3, 6):
        weights = gamma ** torch.arange(7 - t, dtype=torch.float32)
        tail = (weights * net(obs[t:], action[t:])).sum()
        expected = torch.cat([g.flatten() for g in torch.autograd.grad(tail, net.parameters())])
        torch.testing.assert_close(mc[t].float(), expected, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(discounted_grad_sum(net, obs, action, gamma), mc[0])


def test_monte_carlo_rejects_mismatched_rows() -> None:
    net = RewardMLP(3, 2, hidden_dim=8)
    with pytest.raises(ValueError, match="matching rows"):
        monte_carlo_q_gradients(net, torch.zeros(4, 3), torch.zeros(3, 2), 0.9)


def test_direction_agreement_is_exact_for_the_truth_and_flips_for_its_negative() -> None:
    torch.manual_seed(1)
    expert, learner = torch.randn(20).double(), torch.randn(20).double()
    same = direction_agreement(expert, learner, expert, learner)
    assert same["direction_cosine"] == pytest.approx(1.0)
    assert same["expert_relative_error"] == same["learner_relative_error"] == 0.0
    swapped = direction_agreement(learner, expert, expert, learner)  # g_E - g_L reversed
    assert swapped["direction_cosine"] == pytest.approx(-1.0)
    assert swapped["direction_relative_error"] == pytest.approx(2.0)
