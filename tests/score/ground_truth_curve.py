"""Error curves of score-learning on the tabular ground truth (for docs/score.md).

`python -m tests.score.ground_truth_curve [--steps 6000] [--seeds 3] [--out docs]` runs
Algorithm 2 in each mode of tests.score.tabular_problem.MODES for several learner/sampler seeds
and records ||g_psi - G||_F / ||G||_F (and, online_expected, the score network's error against
Eq. 3) every `--every` iterations. Writes <out>/score_ground_truth.json and .png.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from gac.score import score_learning
from tests.score.tabular_problem import (
    MODES,
    all_pairs,
    collect,
    learned_table,
    make_problem,
    make_run,
    relative_error,
)


def curves(num_steps: int, every: int, seeds: list[int]) -> dict[str, Any]:
    problem = make_problem(seed=0)
    buffer = collect(problem, 50_000, seed=1)
    S, A = problem.num_states, problem.num_actions
    out: dict[str, Any] = {"steps": list(range(every, num_steps + 1, every)), "modes": {}}
    for mode in MODES:
        per_seed, score_per_seed, seconds = [], [], []
        for seed in seeds:
            run = make_run(problem, buffer, mode, seed, use_score_net=mode == "online_expected")
            pi = run.target_policy
            exact_score = run.exact - np.einsum("sa,sad->sd", pi, run.exact)[:, None, :]
            errors, score_errors = [], []
            start = time.perf_counter()
            for _ in out["steps"]:
                score_learning(
                    problem.reward, run.learner, run.sampler, every, run.policy, run.rl_step
                )
                errors.append(relative_error(learned_table(run.learner, S, A), run.exact))
                if run.learner.score_net is not None:
                    s = run.learner.score(*all_pairs(S, A)).double().numpy().reshape(S, A, -1)
                    score_errors.append(relative_error(s, exact_score))
            seconds.append(time.perf_counter() - start)
            per_seed.append(errors)
            if score_errors:
                score_per_seed.append(score_errors)
        out["modes"][mode] = {"errors": per_seed, "seconds": seconds}
        if score_per_seed:
            out["modes"][mode]["score_errors"] = score_per_seed
    return out


def plot(results: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = np.asarray(results["steps"])
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for mode, data in results["modes"].items():
        errors = np.asarray(data["errors"])
        line = ax.plot(steps, errors.mean(0), label=f"g_psi, {mode}")[0]
        ax.fill_between(steps, errors.min(0), errors.max(0), color=line.get_color(), alpha=0.2)
        if "score_errors" in data:
            score = np.asarray(data["score_errors"])
            ax.plot(steps, score.mean(0), "--", color=line.get_color(), label=f"s_omega, {mode}")
    ax.set_yscale("log")
    ax.set_xlabel("score-learning iterations (batch 256)")
    ax.set_ylabel("||estimate - exact||_F / ||exact||_F")
    ax.set_title("Score-learning vs exact Q-gradient (S=6, A=3, gamma=0.8, P=34)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=6000)
    parser.add_argument("--every", type=int, default=100)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--out", default="docs")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    results = curves(args.steps, args.every, list(range(args.seeds)))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "score_ground_truth.json").write_text(json.dumps(results) + "\n")
    plot(results, out / "score_ground_truth.png")
    for mode, data in results["modes"].items():
        final = np.asarray(data["errors"])[:, -1]
        print(f"{mode}: final error {final.mean():.4f} (seeds {np.round(final, 4).tolist()})")
    return results


if __name__ == "__main__":
    main()
