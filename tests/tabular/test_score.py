"""Q-gradients and Bellman scores against central finite differences and torch autograd."""

import numpy as np
import pytest
import torch

from gac.tabular import (
    bellman_score,
    conditional_occupancy,
    log_soft_policy,
    q_gradient,
    soft_policy,
    soft_q,
    tabular_reward,
)
from tests.tabular.conftest import central_differences, linear_reward, make_mdp, nonlinear_reward

S, A = 6, 3


def torch_soft_q(mdp, reward_fn, theta, iterations):
    """Soft value iteration (Eq. 2) written in torch, to differentiate through."""
    P = torch.as_tensor(mdp.P.toarray()).reshape(mdp.num_states, mdp.num_actions, -1)
    r = reward_fn(theta)
    q = r
    qs = [q]
    for _ in range(iterations):
        q = r + mdp.gamma * P @ torch.logsumexp(q, dim=-1)
        qs.append(q)
    return torch.stack(qs) if mdp.finite else q


def torch_reward_fn(reward):
    if hasattr(reward, "fn"):
        return reward.fn
    features = torch.as_tensor(reward.features)
    return lambda th: features @ th


def rewards(kind):
    return linear_reward(3, S, A) if kind == "linear" else nonlinear_reward(3, S, A)


@pytest.mark.parametrize("kind", ["linear", "nonlinear"])
@pytest.mark.parametrize("method", ["solve", "iteration"])
def test_q_gradient_matches_finite_differences_and_autograd(kind, method, sparse, horizon):
    mdp = make_mdp(2, S, A, gamma=0.8, horizon=horizon, sparse=sparse)
    reward = rewards(kind)
    theta = np.linspace(-0.5, 0.5, reward.dim)
    g = q_gradient(mdp, reward, theta, method=method)

    fd = central_differences(lambda th: soft_q(mdp, reward, th), theta)
    scale = np.max(np.abs(fd))
    assert np.max(np.abs(g - fd)) < 1e-6 * max(scale, 1.0)

    iterations = horizon if horizon is not None else 250  # 0.8^250 ~ 1e-24
    fn = torch_reward_fn(reward)
    jac = torch.func.jacrev(lambda th: torch_soft_q(mdp, fn, th, iterations))(
        torch.as_tensor(theta)
    )
    np.testing.assert_allclose(g, jac.numpy(), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("kind", ["linear", "nonlinear"])
def test_bellman_score_is_the_gradient_of_the_log_policy(kind, sparse, horizon):
    mdp = make_mdp(4, S, A, gamma=0.85, horizon=horizon, sparse=sparse)
    reward = rewards(kind)
    theta = np.linspace(0.3, -0.2, reward.dim)
    s = bellman_score(mdp, reward, theta)
    fd = central_differences(lambda th: log_soft_policy(soft_q(mdp, reward, th)), theta)
    np.testing.assert_allclose(s, fd, atol=1e-7)
    # E_{a ~ pi}[s(x, a)] = 0: scores are centred per state (Eq. 3)
    pi = soft_policy(soft_q(mdp, reward, theta))
    np.testing.assert_allclose(np.einsum("...sa,...sad->...sd", pi, s), 0.0, atol=1e-12)


def test_theorem1_tabular_q_gradient_is_the_conditional_occupancy(horizon):
    """For r_theta(x, a) = theta[x, a], grad Q(x, a) = rho_pi(. | x, a) (Theorem 1)."""
    mdp = make_mdp(5, S, A, gamma=0.9, horizon=horizon)
    reward = tabular_reward(S, A)
    theta = np.random.default_rng(0).normal(size=S * A)
    pi = soft_policy(soft_q(mdp, reward, theta))
    g = q_gradient(mdp, reward, theta)
    if horizon is None:
        rho = conditional_occupancy(mdp, pi)
        np.testing.assert_allclose(g, rho.reshape(S, A, S * A), atol=1e-10)
    else:
        for t in range(horizon + 1):
            rho = conditional_occupancy(mdp, pi, t=t)
            np.testing.assert_allclose(g[t], rho.reshape(S, A, S * A), atol=1e-10)


def test_finite_horizon_times_and_float32():
    mdp = make_mdp(6, S, A, gamma=0.9, horizon=7)
    reward = linear_reward(6, S, A)
    theta = np.ones(reward.dim)
    full = q_gradient(mdp, reward, theta)
    last = q_gradient(mdp, reward, theta, times=[7], dtype=np.float32)
    assert last.shape == (1, S, A, reward.dim) and last.dtype == np.float32
    np.testing.assert_allclose(last[0], full[7], rtol=1e-5, atol=1e-5)
    with pytest.raises(ValueError, match="times"):
        q_gradient(mdp, reward, theta, times=[8])


def test_large_sparse_solve_matches_score_iteration():
    """Above the direct-solve size the iterative path is used; it must agree with Algorithm 1."""
    import scipy.sparse as sp

    from gac.tabular import LinearReward, TabularMDP

    rng = np.random.default_rng(0)
    S, A, k, d = 4000, 2, 5, 3
    rows = np.repeat(np.arange(S * A), k)
    cols = rng.integers(S, size=S * A * k)
    vals = rng.random(S * A * k)
    P = sp.csr_matrix((vals, (rows, cols)), shape=(S * A, S))
    P = sp.diags(1.0 / np.asarray(P.sum(1)).ravel()) @ P
    mdp = TabularMDP(P, np.full(S, 1.0 / S), 0.95)
    reward = LinearReward(rng.normal(size=(S, A, d)))
    theta = rng.normal(size=d)
    g_solve = q_gradient(mdp, reward, theta, method="solve")
    g_iter = q_gradient(mdp, reward, theta, method="iteration")
    np.testing.assert_allclose(g_solve, g_iter, atol=1e-9)
