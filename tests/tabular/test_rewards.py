import numpy as np
import pytest
import torch

from gac.tabular import LinearReward, ModuleReward, tabular_reward


def test_module_reward_jacobian_matches_autograd_and_leaves_the_module_alone():
    torch.manual_seed(0)
    S, A = 4, 3
    net = torch.nn.Sequential(torch.nn.Linear(S + A, 5), torch.nn.Tanh(), torch.nn.Linear(5, 1))
    inputs = torch.cat(
        [torch.eye(S).repeat_interleave(A, 0), torch.eye(A).repeat(S, 1)], dim=1
    )  # one-hot (state, action), rows x * A + a
    reward = ModuleReward(net, inputs, S, A)
    assert next(net.parameters()).dtype == torch.float32  # not cast in place
    theta = reward.initial_theta()
    values = reward.values(theta)
    np.testing.assert_allclose(
        values.ravel(), net(inputs).detach().double().numpy().ravel(), rtol=1e-6
    )
    jac = reward.jacobian(theta)
    net64 = net.double()
    out = net64(inputs.double()).sum()  # rows are independent: row i's gradient is jac[i]
    for i in range(S * A):
        net64.zero_grad()
        net64(inputs.double())[i, 0].backward()
        grad = torch.cat([p.grad.reshape(-1) for p in net64.parameters()]).numpy()
        np.testing.assert_allclose(jac.reshape(S * A, -1)[i], grad, rtol=1e-10, atol=1e-12)
    assert out.requires_grad


def test_linear_reward_checks_theta_shape():
    reward = tabular_reward(2, 2)
    assert reward.dim == 4
    with pytest.raises(ValueError, match="theta must have shape"):
        reward.values(np.zeros(3))
    with pytest.raises(ValueError, match="features"):
        LinearReward(np.zeros((2, 2)))
