"""Maths layer: per-sample reward gradients against autograd, closed form against torch.func."""

import pytest
import torch
from torch import nn

from gac.score import RewardMLP, num_params, per_sample_reward_grad, write_flat_grad
from gac.score.reward_grad import func_per_sample_grad, sequential_per_sample_grad


def autograd_rows(reward: nn.Module, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    """grad_theta r(x_b, a_b) one sample at a time with torch.autograd.grad: [B, P]."""
    rows = []
    for b in range(obs.shape[0]):
        out = reward(obs[b : b + 1], action[b : b + 1]).sum()
        grads = torch.autograd.grad(out, list(reward.parameters()), allow_unused=True)
        rows.append(
            torch.cat(
                [
                    (torch.zeros_like(p) if g is None else g).reshape(-1)
                    for g, p in zip(grads, reward.parameters(), strict=True)
                ]
            )
        )
    return torch.stack(rows)


class Bilinear(nn.Module):
    """A reward that is not a SequentialReward: r = tanh(LN(W x)) . (U a) + c, output [B, 1]."""

    def __init__(self) -> None:
        super().__init__()
        self.w = nn.Linear(4, 5)
        self.norm = nn.LayerNorm(5)
        self.u = nn.Linear(2, 5, bias=False)
        self.c = nn.Parameter(torch.tensor(0.3))

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        h = torch.tanh(self.norm(self.w(obs)))
        return ((h * self.u(action)).sum(-1) + self.c).unsqueeze(-1)


def data(batch: int = 7, obs_dim: int = 4, action_dim: int = 2, dtype=torch.float64):
    gen = torch.Generator().manual_seed(0)
    return (
        torch.randn(batch, obs_dim, generator=gen, dtype=dtype),
        torch.randn(batch, action_dim, generator=gen, dtype=dtype),
    )


@pytest.mark.parametrize("make", [lambda: RewardMLP(4, 2, 8, 2), Bilinear])
def test_func_matches_autograd(make) -> None:
    torch.manual_seed(1)
    reward = make().double()
    obs, action = data()
    got = func_per_sample_grad(reward, obs, action)
    assert got.shape == (7, num_params(reward))
    torch.testing.assert_close(got, autograd_rows(reward, obs, action), atol=1e-12, rtol=1e-10)


@pytest.mark.parametrize("activation", [nn.ReLU, nn.Tanh, nn.ELU, nn.LeakyReLU])
@pytest.mark.parametrize("hidden_depth", [0, 1, 2])
@pytest.mark.parametrize("sigmoid", [True, False])
def test_closed_form_matches_func(activation, hidden_depth, sigmoid) -> None:
    torch.manual_seed(2)
    reward = RewardMLP(4, 2, 6, hidden_depth, activation=activation, sigmoid=sigmoid).double()
    obs, action = data()
    closed = per_sample_reward_grad(reward, obs, action, method="closed_form")
    func = per_sample_reward_grad(reward, obs, action, method="func")
    torch.testing.assert_close(closed, func, atol=1e-12, rtol=1e-10)


@pytest.mark.parametrize("hidden_depth", [0, 1])
def test_state_only_reward_ignores_the_action_and_its_closed_form_matches_func(
    hidden_depth,
) -> None:
    torch.manual_seed(5)
    reward = RewardMLP(4, 2, 6, hidden_depth, state_only=True).double()
    obs, action = data()
    assert reward.net[0].in_features == 4  # the state alone
    torch.testing.assert_close(reward(obs, action), reward(obs, torch.zeros_like(action)))
    closed = per_sample_reward_grad(reward, obs, action, method="closed_form")
    func = per_sample_reward_grad(reward, obs, action, method="func")
    assert closed.shape == (7, num_params(reward))
    torch.testing.assert_close(closed, func, atol=1e-12, rtol=1e-10)
    with pytest.raises(ValueError, match="action must be"):
        reward(obs, action[:, :1])  # the action is still checked against the env's


def test_parameter_order_is_parameters_to_vector() -> None:
    """Summing per-sample rows gives the batch gradient laid out by parameters_to_vector."""
    torch.manual_seed(3)
    reward = RewardMLP(4, 2, 5, 1).double()
    obs, action = data()
    reward.zero_grad()
    reward(obs, action).sum().backward()
    flat = nn.utils.parameters_to_vector(p.grad for p in reward.parameters())
    for method in ("func", "closed_form"):
        rows = per_sample_reward_grad(reward, obs, action, method=method)
        torch.testing.assert_close(rows.sum(0), flat, atol=1e-12, rtol=1e-10)
    # the first block is W_0 [5, 6] row-major: d r / d W_0[i, j] = delta_i * input_j
    assert num_params(reward) == 5 * 6 + 5 + 5 + 1


def test_auto_picks_closed_form_and_float32_agrees() -> None:
    torch.manual_seed(4)
    reward = RewardMLP(4, 2)
    obs, action = data(dtype=torch.float32)
    auto = per_sample_reward_grad(reward, obs, action)
    torch.testing.assert_close(
        auto, sequential_per_sample_grad(reward.net, reward.inputs(obs, action))
    )
    torch.testing.assert_close(
        auto, func_per_sample_grad(reward, obs, action), atol=1e-6, rtol=1e-5
    )
    assert not auto.requires_grad


def test_bad_inputs_raise_clear_errors() -> None:
    reward = RewardMLP(4, 2)
    obs, action = data(dtype=torch.float32)
    with pytest.raises(ValueError, match="same B"):
        per_sample_reward_grad(reward, obs, action[:3])
    with pytest.raises(ValueError, match="unknown method"):
        per_sample_reward_grad(reward, obs, action, method="fd")
    with pytest.raises(ValueError, match="SequentialReward"):
        per_sample_reward_grad(Bilinear(), obs, action, method="closed_form")
    two_outputs = nn.Sequential(nn.Linear(6, 2))
    with pytest.raises(ValueError, match="scalar-output"):
        sequential_per_sample_grad(two_outputs, torch.cat([obs, action], -1))
    with pytest.raises(ValueError, match="does not support"):
        sequential_per_sample_grad(nn.Sequential(nn.Linear(4, 3), nn.Softmax(-1)), obs)


def test_write_flat_grad_round_trips_parameters_to_vector_order() -> None:
    torch.manual_seed(5)
    reward = RewardMLP(4, 2, 5, 1).double()
    obs, action = data()
    reward.zero_grad()
    reward(obs, action).sum().backward()
    expected = nn.utils.parameters_to_vector(p.grad for p in reward.parameters()).clone()
    reward.zero_grad(set_to_none=True)
    write_flat_grad(reward, per_sample_reward_grad(reward, obs, action).sum(0))
    got = nn.utils.parameters_to_vector(p.grad for p in reward.parameters())
    torch.testing.assert_close(got, expected, atol=1e-12, rtol=1e-10)
    with pytest.raises(ValueError, match="flat gradient"):
        write_flat_grad(reward, torch.zeros(3))
