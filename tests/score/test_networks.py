"""Component layer: shapes and input checks of g_psi, s_omega and the reward MLP."""

import pytest
import torch

from gac.score import QGradientNet, RewardMLP, ScoreNet, num_params


def test_shapes() -> None:
    obs, action = torch.randn(5, 3), torch.randn(5, 2)
    reward = RewardMLP(3, 2)
    assert reward(obs, action).shape == (5,)
    assert ((reward(obs, action) > 0) & (reward(obs, action) < 1)).all()  # sigmoid output
    assert num_params(reward) == (3 + 2) * 64 + 64 + 64 + 1
    assert QGradientNet(3, 2, 17, 32, 2)(obs, action).shape == (5, 17)
    assert ScoreNet(3, 2, 17, 32, 1)(obs, action).shape == (5, 17)


def test_indicator_selects_a_different_function() -> None:
    torch.manual_seed(0)
    net = QGradientNet(3, 2, 4, 16, 1, num_indicators=2, zero_init_output=False)
    obs, action = torch.randn(6, 3), torch.randn(6, 2)
    learner_g, expert_g = net(obs, action, 0), net(obs, action, 1)
    assert (learner_g - expert_g).abs().max() > 1e-3
    mixed = net(obs, action, torch.tensor([0, 1, 0, 1, 0, 1]))
    torch.testing.assert_close(mixed[0::2], learner_g[0::2])
    torch.testing.assert_close(mixed[1::2], expert_g[1::2])


def test_zero_init_output_starts_from_zero() -> None:
    obs, action = torch.randn(5, 3), torch.randn(5, 2)
    assert QGradientNet(3, 2, 7, 16, 2)(obs, action).abs().max() == 0.0
    assert ScoreNet(3, 2, 7, 16, 2)(obs, action).abs().max() == 0.0
    assert QGradientNet(3, 2, 7, 16, 2, zero_init_output=False)(obs, action).abs().max() > 0.0


def test_bad_inputs_raise() -> None:
    net = QGradientNet(3, 2, 4, 16, 1, num_indicators=2)
    obs, action = torch.randn(6, 3), torch.randn(6, 2)
    with pytest.raises(ValueError, match="indicator"):
        net(obs, action)
    with pytest.raises(ValueError, match="indicator"):
        net(obs, action, 2)
    with pytest.raises(ValueError, match="obs must be"):
        net(torch.randn(6, 4), action, 0)
    with pytest.raises(ValueError, match="action must be"):
        net(obs, action[:2], 0)
    with pytest.raises(ValueError, match="num_indicators=0"):
        QGradientNet(3, 2, 4, 8, 1)(obs, action, 0)
    with pytest.raises(ValueError, match="param_dim"):
        QGradientNet(3, 2, 0)
