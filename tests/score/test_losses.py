"""Maths layer: Eq. 4 and Eq. 5 targets/losses and the soft target update, on hand numbers."""

import pytest
import torch
from torch import nn

from gac.score import (
    expected_over_actions,
    q_gradient_loss,
    q_gradient_target,
    score_loss,
    score_target,
    soft_update,
)


def test_q_gradient_target_eq4() -> None:
    reward_grad = torch.tensor([[1.0, 2.0], [3.0, 4.0]])
    next_g = torch.tensor([[10.0, 20.0], [30.0, 40.0]])
    # per-sample discount, second sample terminal
    got = q_gradient_target(reward_grad, next_g, torch.tensor([[0.9], [0.0]]))
    torch.testing.assert_close(got, torch.tensor([[10.0, 20.0], [3.0, 4.0]]))
    torch.testing.assert_close(
        q_gradient_target(reward_grad, next_g, torch.tensor([0.5, 0.5])),
        torch.tensor([[6.0, 12.0], [18.0, 24.0]]),
    )
    torch.testing.assert_close(
        q_gradient_target(reward_grad, next_g, 0.1), torch.tensor([[2.0, 4.0], [6.0, 8.0]])
    )
    with pytest.raises(ValueError, match="next_g"):
        q_gradient_target(reward_grad, next_g[:1], 0.9)
    with pytest.raises(ValueError, match="discount"):
        q_gradient_target(reward_grad, next_g, torch.ones(3))


def test_expected_over_actions() -> None:
    values = torch.arange(12.0).reshape(2, 3, 2)  # [B=2, A=3, P=2]
    probs = torch.tensor([[1.0, 0.0, 0.0], [0.25, 0.25, 0.5]])
    expected = torch.tensor(
        [[0.0, 1.0], [0.25 * 6 + 0.25 * 8 + 0.5 * 10, 0.25 * 7 + 0.25 * 9 + 0.5 * 11]]
    )
    torch.testing.assert_close(expected_over_actions(values, probs), expected)
    with pytest.raises(ValueError, match="disagree"):
        expected_over_actions(values, probs[:, :2])


def test_losses_are_mean_squared_errors_without_target_gradient() -> None:
    g = torch.tensor([[1.0, 2.0]], requires_grad=True)
    target = torch.tensor([[0.0, 4.0]], requires_grad=True)
    loss = q_gradient_loss(g, target)
    assert loss.item() == pytest.approx((1.0 + 4.0) / 2)
    loss.backward()
    torch.testing.assert_close(g.grad, torch.tensor([[1.0, -2.0]]))
    assert target.grad is None
    assert score_loss(torch.zeros(2, 3), torch.ones(2, 3)).item() == pytest.approx(1.0)


def test_score_target_eq5() -> None:
    torch.testing.assert_close(
        score_target(torch.tensor([[3.0, 1.0]]), torch.tensor([[1.0, 1.0]])),
        torch.tensor([[2.0, 0.0]]),
    )
    with pytest.raises(ValueError):
        score_target(torch.zeros(2, 3), torch.zeros(2, 4))


def test_soft_update_mixes_with_alpha_g() -> None:
    source, target = nn.Linear(2, 1), nn.Linear(2, 1)
    nn.init.constant_(source.weight, 1.0), nn.init.constant_(source.bias, 2.0)
    nn.init.constant_(target.weight, 0.0), nn.init.constant_(target.bias, 0.0)
    soft_update(target, source, 0.25)
    torch.testing.assert_close(target.weight, torch.full((1, 2), 0.25))
    torch.testing.assert_close(target.bias, torch.full((1,), 0.5))
    soft_update(target, source, 1.0)
    torch.testing.assert_close(target.bias, torch.full((1,), 2.0))
    with pytest.raises(ValueError, match="alpha_g"):
        soft_update(target, source, 1.5)
