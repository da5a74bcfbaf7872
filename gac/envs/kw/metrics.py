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
    """Mean over agents of sum_k discount^k log pi_k(a_k | s_k) under `solution`."""
    if solution.log_policy is None:
        raise ValueError("log_likelihood needs a solution with log_policy")
    n, t = demos.state.shape
    total = 0.0
    for k in range(t):
        lp = solution.log_policy[k][demos.type_id, demos.state[:, k], demos.action[:, k]]
        total += discount**k * float(np.sum(lp))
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
