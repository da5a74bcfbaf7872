import numpy as np

from gac.tabular import log_soft_policy, soft_bellman, soft_policy, soft_q
from tests.tabular.conftest import linear_reward, make_mdp


def test_infinite_horizon_is_the_soft_bellman_fixed_point(sparse):
    mdp = make_mdp(0, gamma=0.95, sparse=sparse)
    reward = linear_reward(0, 6, 3)
    theta = np.array([0.5, -1.0, 2.0, 0.1])
    q = soft_q(mdp, reward, theta)
    residual = soft_bellman(mdp, reward.values(theta), q) - q
    assert np.max(np.abs(residual)) < 1e-9


def test_finite_horizon_backward_indexing():
    mdp = make_mdp(1, horizon=4)
    reward = linear_reward(1, 6, 3)
    theta = np.ones(4)
    q = soft_q(mdp, reward, theta)
    r = reward.values(theta)
    assert q.shape == (5, 6, 3)
    np.testing.assert_allclose(q[0], r)
    for t in range(1, 5):
        np.testing.assert_allclose(q[t], soft_bellman(mdp, r, q[t - 1]))


def test_policies_are_row_stochastic_and_logs_consistent():
    q = np.random.default_rng(0).normal(size=(3, 5, 4)) * 10
    pi = soft_policy(q)
    np.testing.assert_allclose(pi.sum(-1), 1.0)
    np.testing.assert_allclose(np.exp(log_soft_policy(q)), pi)
