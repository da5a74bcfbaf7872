"""Reward-identification metrics of Table 1 and the demonstrations' log-likelihood."""

from __future__ import annotations

import numpy as np

from gac.envs.kw.paths import PathRewards
from gac.envs.kw.simulate import Demos
from gac.envs.kw.solve import KWModel, Solution


def reward_mse(paths: PathRewards, theta_true: np.ndarray, theta_hat: np.ndarray) -> float:
    """MSE between r_true and r_hat on the demonstrations' state-actions after the best additive
    constant (rewards are identified up to a shift): the variance of r_true - r_hat."""
    diff = paths.values(theta_true) - paths.values(theta_hat)
    return float(np.mean((diff - diff.mean()) ** 2))


def param_mse(theta_true: np.ndarray, theta_hat: np.ndarray) -> float:
    """Mean squared parameter error in model units (log-wage coefficients, thousand dollars)."""
    return float(np.mean((np.asarray(theta_true) - np.asarray(theta_hat)) ** 2))


def log_likelihood(solution: Solution, demos: Demos, discount: float = 1.0) -> float:
    """Mean over agents of sum_k discount^k log pi_k(a_k | s_k) under `solution`: from its
    log_policy, or from its query_log_policy when the pass was queried at `demos.query()`
    (a probability-form solve)."""
    n, t = demos.state.shape
    if solution.log_policy is None:
        at = solution.query_log_policy
        if at is None or at.shape != (n * t,):
            raise ValueError(
                "log_likelihood needs a solution with log_policy, or one queried at the demos"
            )
        return weighted_log_likelihood(at.reshape(n, t), discount)
    lp = np.stack(
        [solution.log_policy[k][demos.type_id, demos.state[:, k], demos.action[:, k]]
         for k in range(t)],
        axis=1,
    )  # fmt: skip
    return weighted_log_likelihood(lp, discount)


def weighted_log_likelihood(log_pi: np.ndarray, discount: float = 1.0) -> float:
    """Mean over agents of sum_k discount^k log_pi[i, k], log_pi (N, T)."""
    n, t = log_pi.shape
    total = 0.0
    for k in range(t):
        total += discount**k * float(np.sum(log_pi[:, k]))
    return total / n


def evaluate_estimate(
    model: KWModel, demos: Demos, paths: PathRewards, theta_true: np.ndarray, theta_hat: np.ndarray
) -> dict[str, float]:
    """`eval/reward_mse`, `eval/param_mse`, `eval/log_likelihood` (per agent) of an estimate."""
    from gac.envs.kw.solve import solve

    sol = solve(model, theta_hat)
    return {
        "eval/reward_mse": reward_mse(paths, theta_true, theta_hat),
        "eval/param_mse": param_mse(theta_true, theta_hat),
        "eval/log_likelihood": log_likelihood(sol, demos),
    }
