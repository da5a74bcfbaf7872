"""Standard errors of the tabular reward estimates (MLE and exact GAC) from per-trajectory scores.

Both estimators solve an estimating equation g(theta) = mean_n psi_n(theta) - l2 theta = 0 over the
N demonstrations, with per-trajectory contributions (`trajectory_scores`):
- `likelihood` (algo=mle): psi_n = sum_k w_k s_{T-k}(x_k, a_k), the Bellman scores along the
  trajectory (Definition 1), w_k = gamma^k (the paper's discounted objective) or 1 (the plain
  likelihood of the decisions);
- `q_gradient` / `occupancy` (algo=gac, Theorem 2 with sampled demonstrations; the two forms are
  the same estimator): psi_n = sum_k gamma^k grad r(x_k, a_k) - E_{rho_theta}[grad r], the
  trajectory's Monte Carlo expert Q-gradient minus the learner's exact expectation.
The sandwich covariance H^{-1} (S^T S) H^{-1} (S: the centred psi_n; H: N times the Jacobian of g,
by central differences of the exact gradient) holds for both; BHHH (S^T S)^{-1} only for the plain
likelihood without a ridge term (the information equality), and is reported only there.
Coordinates held fixed (a normalisation such as one feature's coefficient at 0) are known
constants: excluded, NaN standard errors.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from gac.estimation.inference import (
    central_difference_jacobian,
    contrast_std_error,
    covariances,
)
from gac.tabular.demonstrations import Demonstrations
from gac.tabular.irl import expert_contributions, learner_term, likelihood_contributions
from gac.tabular.mdp import TabularMDP
from gac.tabular.problem import TabularProblem
from gac.tabular.rewards import Reward
from gac.tabular.soft_vi import soft_policy, soft_q

FORMS = ("likelihood", "q_gradient", "occupancy")
# Smallest eigenvalue magnitude (relative to the largest) of an invertible information matrix:
# below it, a direction is not identified (finite differences blur an exact 0 to ~1e-12).
RCOND = 1e-9


def trajectory_scores(
    mdp: TabularMDP,
    reward: Reward,
    theta: np.ndarray,
    demos: Demonstrations,
    form: str,
    discounted: bool = True,
) -> np.ndarray:
    """psi_n(theta) for each demonstration (module docstring), shape (N, d); their mean is the
    exact gradient the estimator ascends (before its ridge term)."""
    if form not in FORMS:
        raise ValueError(f"unknown form {form!r}; choose from {FORMS}")
    jac = np.asarray(reward.jacobian(theta), dtype=np.float64)
    policy = soft_policy(soft_q(mdp, reward, theta))
    if form == "likelihood":
        return likelihood_contributions(mdp, jac, policy, demos, discounted)
    return expert_contributions(mdp, jac, demos) - learner_term(mdp, jac, policy, form)


def fixed_mask(names: Sequence[str], fixed: Sequence[str | int]) -> np.ndarray:
    """Boolean (d,) mask of the coordinates named (or indexed) in `fixed`; ValueError naming an
    unknown one."""
    mask = np.zeros(len(names), dtype=bool)
    for item in fixed:
        if isinstance(item, str) and item in names:
            mask[list(names).index(item)] = True
        elif isinstance(item, int) and not isinstance(item, bool) and 0 <= item < len(names):
            mask[item] = True
        else:
            raise ValueError(f"fixed parameter {item!r} is not one of {list(names)}")
    return mask


def contrast_vector(names: Sequence[str], weights: Mapping[str, float]) -> np.ndarray:
    """c (d,) with c[names.index(name)] = weight for each name in `weights`."""
    c = np.zeros(len(names))
    for name, w in weights.items():
        if name not in names:
            raise ValueError(f"contrast uses {name!r}, not one of {list(names)}")
        c[list(names).index(name)] += float(w)
    return c


def std_errors(
    problem: TabularProblem,
    theta: np.ndarray,
    demos: Demonstrations,
    form: str,
    l2: float = 0.0,
    discounted: bool = True,
    fixed: Sequence[str | int] = (),
    contrasts: Mapping[str, Mapping[str, float]] | None = None,
    step: float = 1e-3,
) -> dict:
    """Standard errors of `theta` (the estimate from `demos` by `form`), JSON-ready:
    `std_err_sandwich` per parameter (NaN where fixed); `std_err_bhhh` (None unless the objective
    is the plain likelihood, see the module docstring, then also a `std_err_bhhh_note`);
    `cov_sandwich` (and `cov_bhhh`); `contrasts`: per name its `weights`, `value` (c . theta) and
    standard errors; `num_trajectories`. ValueError if a free direction is not identified."""
    mdp, reward, names = problem.mdp, problem.reward, problem.feature_names
    theta = np.asarray(theta, dtype=np.float64)
    scale = (~fixed_mask(names, fixed)).astype(np.float64)
    n = demos.num_trajectories

    def total_gradient(t: np.ndarray) -> np.ndarray:
        scores = trajectory_scores(mdp, reward, t, demos, form, discounted)
        return scores.sum(axis=0) - n * l2 * t

    hessian = central_difference_jacobian(total_gradient, theta, scale, step)
    scores = trajectory_scores(mdp, reward, theta, demos, form, discounted)
    cov_b, cov_s = covariances(scores - scores.mean(axis=0), hessian, scale, rcond=RCOND)
    plain = form == "likelihood" and (not discounted or mdp.gamma == 1.0) and l2 == 0.0
    out: dict = {
        "std_err_sandwich": np.sqrt(np.diag(cov_s)).tolist(),
        "cov_sandwich": cov_s.tolist(),
        "std_err_bhhh": np.sqrt(np.diag(cov_b)).tolist() if plain else None,
        "num_trajectories": n,
    }
    if plain:
        out["cov_bhhh"] = cov_b.tolist()
    else:
        out["std_err_bhhh_note"] = (
            "BHHH needs the plain likelihood (algo=mle, algo.tabular.discounted=false, l2 = 0); "
            "this estimator's objective is not one, so only the sandwich applies"
        )
    out["contrasts"] = {}
    for name, weights in (contrasts or {}).items():
        c = contrast_vector(names, weights)
        out["contrasts"][name] = {
            "weights": dict(weights),
            "value": float(c @ theta),
            "std_err_sandwich": contrast_std_error(cov_s, c),
            "std_err_bhhh": contrast_std_error(cov_b, c) if plain else None,
        }
    return out
