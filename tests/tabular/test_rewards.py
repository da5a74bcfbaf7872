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
    assert jac.shape == (S, A, reward.dim)
    # central finite differences of values() in theta: the Jacobian is that of values(), and
    # values() follows theta (not the module's own parameters)
    eps = 1e-6
    for k in range(reward.dim):
        step = np.zeros(reward.dim)
        step[k] = eps
        fd = (reward.values(theta + step) - reward.values(theta - step)) / (2 * eps)
        np.testing.assert_allclose(jac[..., k], fd, rtol=1e-6, atol=1e-8)
    # evaluating at another theta leaves the caller's module as it was
    before = [p.detach().clone() for p in net.parameters()]
    moved = reward.values(theta + 0.5)
    assert np.abs(moved - values).max() > 1e-3
    for p, b in zip(net.parameters(), before, strict=True):
        assert torch.equal(p.detach(), b)
    net64 = net.double()
    for i in range(S * A):  # rows are independent: row i's gradient is jac[i]
        net64.zero_grad()
        net64(inputs.double())[i, 0].backward()
        grad = torch.cat([p.grad.reshape(-1) for p in net64.parameters()]).numpy()
        np.testing.assert_allclose(jac.reshape(S * A, -1)[i], grad, rtol=1e-10, atol=1e-12)


def test_linear_reward_checks_theta_shape():
    reward = tabular_reward(2, 2)
    assert reward.dim == 4
    with pytest.raises(ValueError, match="theta must have shape"):
        reward.values(np.zeros(3))
    with pytest.raises(ValueError, match="features"):
        LinearReward(np.zeros((2, 2)))
