"""Theorem 2: both forms agree and equal finite differences of the (discounted) log-likelihood."""

import numpy as np
import pytest

from gac.tabular import (
    Demonstrations,
    demo_log_likelihood,
    expected_log_likelihood,
    fit_maxent_irl,
    log_soft_policy,
    maxent_irl_gradient,
    reward_mse_after_shift,
    sample_demonstrations,
    soft_policy,
    soft_q,
)
from tests.tabular.conftest import central_differences, linear_reward, make_mdp, nonlinear_reward

S, A = 6, 3


@pytest.mark.parametrize("kind", ["linear", "nonlinear"])
def test_both_forms_equal_the_gradient_of_the_expected_log_likelihood(kind, horizon):
    mdp = make_mdp(7, S, A, gamma=0.85, horizon=horizon)
    reward = linear_reward(7, S, A) if kind == "linear" else nonlinear_reward(7, S, A)
    theta_star = np.linspace(1.0, -1.0, reward.dim)
    expert = soft_policy(soft_q(mdp, reward, theta_star))
    theta = np.linspace(-0.3, 0.4, reward.dim)

    eq7 = maxent_irl_gradient(mdp, reward, theta, expert, form="q_gradient")
    eq8 = maxent_irl_gradient(mdp, reward, theta, expert, form="occupancy")
    objective = lambda th: expected_log_likelihood(  # noqa: E731
        mdp, log_soft_policy(soft_q(mdp, reward, th)), expert
    )
    fd = central_differences(objective, theta)
    np.testing.assert_allclose(eq7, eq8, atol=1e-10)
    np.testing.assert_allclose(eq7, fd, rtol=1e-6, atol=1e-7)
    # and the gradient vanishes at the truth
    at_truth = maxent_irl_gradient(mdp, reward, theta_star, expert)
    assert np.max(np.abs(at_truth)) < 1e-9


def test_sampled_demonstrations(horizon):
    mdp = make_mdp(8, S, A, gamma=0.85, horizon=horizon)
    reward = linear_reward(8, S, A)
    expert = soft_policy(soft_q(mdp, reward, np.array([1.0, -1.0, 0.5, 0.0])))
    demos = sample_demonstrations(mdp, expert, 40, np.random.default_rng(0), length=120)
    theta = np.zeros(reward.dim)
    eq7 = maxent_irl_gradient(mdp, reward, theta, demos, form="q_gradient")
    eq8 = maxent_irl_gradient(mdp, reward, theta, demos, form="occupancy")
    np.testing.assert_allclose(eq7, eq8, atol=1e-10)
    lik = maxent_irl_gradient(mdp, reward, theta, demos, form="likelihood")
    fd = central_differences(
        lambda th: demo_log_likelihood(mdp, log_soft_policy(soft_q(mdp, reward, th)), demos), theta
    )
    np.testing.assert_allclose(lik, fd, rtol=1e-6, atol=1e-7)


def test_demonstrations_are_validated():
    mdp = make_mdp(9, S, A, horizon=4)
    with pytest.raises(ValueError, match="length T\\+1"):
        Demonstrations(np.zeros((2, 3), int), np.zeros((2, 3), int)).validate(mdp)
    with pytest.raises(ValueError, match="actions must lie"):
        Demonstrations(np.zeros((2, 5), int), np.full((2, 5), A)).validate(mdp)
    with pytest.raises(ValueError, match="both be"):
        Demonstrations(np.zeros((2, 5), int), np.zeros((2, 4), int))


def test_corrupt_demonstration_file(tmp_path):
    path = tmp_path / "demos.npz"
    path.write_bytes(b"not an npz file")
    with pytest.raises(ValueError, match="cannot read tabular demonstrations"):
        Demonstrations.load(path)


def test_exact_irl_identifies_the_reward_from_exact_occupancies():
    mdp = make_mdp(10, S, A, gamma=0.8)
    reward = linear_reward(10, S, A)
    theta_star = np.array([1.0, -0.5, 0.25, -1.0])
    expert = soft_policy(soft_q(mdp, reward, theta_star))
    result = fit_maxent_irl(mdp, reward, expert, np.zeros(4), num_steps=600, lr=0.05)
    states, actions = np.indices((S, A)).reshape(2, -1)
    mse = reward_mse_after_shift(
        reward.values(theta_star), reward.values(result.theta), states, actions
    )
    assert mse < 1e-8
