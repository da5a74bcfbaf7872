"""First-order counterfactual policies (Eq. 9) beside the exact re-solve."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.special import logsumexp

from gac.tabular.mdp import TabularMDP
from gac.tabular.rewards import Reward
from gac.tabular.score import bellman_score
from gac.tabular.soft_vi import log_soft_policy, soft_q


def counterfactual_log_policy(
    mdp: TabularMDP,
    reward: Reward,
    theta: np.ndarray,
    theta_new: np.ndarray,
    normalize: bool = False,
    score: np.ndarray | None = None,
) -> np.ndarray:
    """Eq. 9: log pi_{theta'} ~= log pi_theta + s_theta . (theta' - theta).

    Returns (S, A) (or (T+1, S, A)). With `normalize=True` the prediction is renormalised over
    actions (a second-order change; the raw Eq. 9 sums to 1 to first order since E_pi[s] = 0).
    Pass a precomputed `score` (from `bellman_score`) to predict many counterfactuals cheaply.
    """
    log_pi = log_soft_policy(soft_q(mdp, reward, theta))
    if score is None:
        score = bellman_score(mdp, reward, theta)
    delta = np.asarray(theta_new, dtype=np.float64) - np.asarray(theta, dtype=np.float64)
    pred = log_pi + score @ delta
    if normalize:
        pred = pred - logsumexp(pred, axis=-1, keepdims=True)
    return pred


class CounterfactualComparison(NamedTuple):
    """Eq. 9's prediction next to the exact re-solve, with errors over all (t,) x, a."""

    predicted_log_policy: np.ndarray
    exact_log_policy: np.ndarray
    max_abs_log_error: float  # max |log pi_pred - log pi_exact|
    max_abs_prob_error: float  # max |pi_pred - pi_exact|


def compare_counterfactual(
    mdp: TabularMDP, reward: Reward, theta: np.ndarray, theta_new: np.ndarray
) -> CounterfactualComparison:
    """Predict with Eq. 9 and re-solve exactly at theta_new."""
    pred = counterfactual_log_policy(mdp, reward, theta, theta_new)
    exact = log_soft_policy(soft_q(mdp, reward, theta_new))
    return CounterfactualComparison(
        pred,
        exact,
        float(np.max(np.abs(pred - exact))),
        float(np.max(np.abs(np.exp(pred) - np.exp(exact)))),
    )
