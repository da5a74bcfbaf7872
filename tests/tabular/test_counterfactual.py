"""Eq. 9: the first-order counterfactual policy is accurate to second order in the reward change."""

import numpy as np

from gac.tabular import compare_counterfactual, counterfactual_log_policy
from tests.tabular.conftest import make_mdp, nonlinear_reward


def test_prediction_error_shrinks_quadratically(horizon):
    mdp = make_mdp(11, 6, 3, gamma=0.9, horizon=horizon)
    reward = nonlinear_reward(11, 6, 3)
    theta = np.array([0.2, -0.1, 0.3])
    direction = np.array([1.0, -0.5, 0.25])
    errors = [
        compare_counterfactual(mdp, reward, theta, theta + eps * direction).max_abs_log_error
        for eps in (0.08, 0.04, 0.02, 0.01)
    ]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(ratios > 3.5) and np.all(ratios < 4.5), (errors, ratios)


def test_normalised_prediction_is_a_distribution():
    mdp = make_mdp(12, 6, 3, gamma=0.9)
    reward = nonlinear_reward(12, 6, 3)
    theta = np.zeros(3)
    pred = counterfactual_log_policy(mdp, reward, theta, theta + 0.3, normalize=True)
    np.testing.assert_allclose(np.exp(pred).sum(-1), 1.0)
