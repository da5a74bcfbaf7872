"""Do the standard errors hold? Coverage of the truth by 95% intervals over simulated samples.

`python -m gac.tabular.coverage --out docs/results/tabular_coverage.json [--replications R]`
draws R samples of N trajectories from the soft-optimal policy of a small problem's true reward,
estimates theta on each (the root of the estimating equation, by Newton's method), and counts how
often theta* lies within 1.96 standard errors, for the MLE (BHHH and sandwich) and exact GAC
(sandwich). Honest intervals cover about 95% of the time.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from gac.estimation.inference import Z_95, central_difference_jacobian
from gac.run.checkpoint import atomic_write_json
from gac.tabular.demonstrations import Demonstrations, sample_demonstrations
from gac.tabular.inference import std_errors, trajectory_scores
from gac.tabular.mdp import TabularMDP
from gac.tabular.problem import TabularProblem, make_problem
from gac.tabular.rewards import LinearReward
from gac.tabular.soft_vi import soft_policy, soft_q


def small_problem(seed: int = 3, horizon: int | None = 3, gamma: float = 1.0) -> TabularProblem:
    """4 states, 2 actions, 2 Gaussian features, theta* = (0.5, -1): every direction identified;
    by default a finite horizon with gamma = 1 (the discounted and plain likelihoods agree)."""
    rng = np.random.default_rng(seed)
    transitions = rng.random((4, 2, 4)) ** 4  # peaked rows
    transitions /= transitions.sum(axis=-1, keepdims=True)
    mdp = TabularMDP(transitions, np.full(4, 0.25), gamma, horizon)
    return make_problem(mdp, LinearReward(rng.normal(size=(4, 2, 2))), ["a", "b"], [0.5, -1.0])


def solve_estimating_equation(
    problem: TabularProblem,
    demos: Demonstrations,
    form: str,
    theta0: np.ndarray,
    discounted: bool = True,
    tol: float = 1e-9,
    max_iter: int = 20,
) -> np.ndarray:
    """The root of sum_n psi_n(theta) (`trajectory_scores`) by Newton's method from `theta0`,
    the Jacobian by central differences; RuntimeError if it does not converge."""
    scale = np.ones(problem.reward.dim)

    def total(t: np.ndarray) -> np.ndarray:
        return trajectory_scores(problem.mdp, problem.reward, t, demos, form, discounted).sum(0)

    theta = np.asarray(theta0, dtype=np.float64).copy()
    for _ in range(max_iter):
        grad = total(theta)
        if np.abs(grad).max() < tol:
            return theta
        theta = theta - np.linalg.solve(central_difference_jacobian(total, theta, scale), grad)
    raise RuntimeError(f"Newton did not converge in {max_iter} steps: gradient {grad}")


def coverage_study(
    problem: TabularProblem,
    form: str,
    replications: int,
    num_trajectories: int,
    seed: int = 1000,
    progress: bool = False,
) -> dict:
    """Coverage of theta* by theta-hat +- 1.96 standard errors over `replications` samples
    (sample r seeded `seed + r`): `{"sandwich": [per parameter], "bhhh": [...] or None}`, plus
    the mean estimate and standard error, the empirical std of the estimates, and the settings."""
    truth = problem.theta_true
    policy = soft_policy(soft_q(problem.mdp, problem.reward, truth))
    hits = {"std_err_sandwich": np.zeros(len(truth)), "std_err_bhhh": np.zeros(len(truth))}
    estimates, sandwich = [], []
    for r in tqdm(range(replications), desc=f"coverage ({form})", disable=not progress):
        demos = sample_demonstrations(
            problem.mdp, policy, num_trajectories, np.random.default_rng(seed + r)
        )
        theta = solve_estimating_equation(problem, demos, form, truth, discounted=False)
        se = std_errors(problem, theta, demos, form, discounted=False)
        for key in hits:
            if se[key] is not None:
                hits[key] += np.abs(theta - truth) <= Z_95 * np.asarray(se[key])
        estimates.append(theta)
        sandwich.append(se["std_err_sandwich"])
    bhhh = se["std_err_bhhh"] is not None
    return {
        "form": form,
        "names": list(problem.feature_names),
        "theta_true": truth.tolist(),
        "replications": replications,
        "num_trajectories": num_trajectories,
        "coverage_sandwich": (hits["std_err_sandwich"] / replications).tolist(),
        "coverage_bhhh": (hits["std_err_bhhh"] / replications).tolist() if bhhh else None,
        "mean_estimate": np.mean(estimates, axis=0).tolist(),
        "std_of_estimates": np.std(estimates, axis=0, ddof=1).tolist(),
        "mean_std_err_sandwich": np.mean(sandwich, axis=0).tolist(),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="the JSON file to write")
    parser.add_argument("--replications", type=int, default=1000)
    parser.add_argument("--num-trajectories", type=int, default=200)
    args = parser.parse_args(argv)
    problem = small_problem()
    start = time.perf_counter()
    studies = [
        coverage_study(problem, form, args.replications, args.num_trajectories, progress=True)
        for form in ("likelihood", "q_gradient")
    ]
    doc = {
        "protocol": {
            "problem": "gac.tabular.coverage.small_problem(seed=3, horizon=3): S = 4, A = 2, "
            "T = 3 (four decisions), gamma = 1, two Gaussian features",
            "estimators": "likelihood: the MLE (algo=mle); q_gradient: exact GAC (Eq. 7), each "
            "the root of its estimating equation by Newton's method",
            "interval": "theta-hat +- 1.96 standard errors",
            "seeds": f"sample r drawn with seed 1000 + r, r < {args.replications}",
        },
        "results": studies,
        "seconds": round(time.perf_counter() - start, 1),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(args.out, doc)
    print(json.dumps({s["form"]: s["coverage_sandwich"] for s in studies}))


if __name__ == "__main__":
    main()
