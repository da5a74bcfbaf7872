"""Cost per env step of each imitation algorithm against SAC alone (`make bench`, or
`python -m bench.bench_algos [--updates 200] [--score-hidden 256 1024]`).

Same batch (the `cpu` preset: 256x2 SAC, batch 256), one torch thread, a replay of 5000 random
transitions and synthetic 1000-step demonstrations with cartpole_swingup's shapes (D=5, A=1),
so no env is stepped: the numbers are the agents' `act` + `update` per env step. GAC is timed
with its Q-gradient network at each `--score-hidden` width (the paper's 1024x2 and a 256x2
matching the cpu preset). Hot spots, profiled apart: the per-sample reward Jacobian
(closed form vs torch.func) and one Eq. 4 step, at cartpole's dim theta (513) and
quadruped_run's (D=78, A=12: 5889).
Results: bench/results/algos.json and bench/results/algos.md.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch

RESULTS = Path(__file__).resolve().parent / "results"
SAC_CPU = {"hidden_dim": 256, "hidden_depth": 2, "lr": 3e-4}
BATCH = 256


def synthetic_demos(obs_dim: int, action_dim: int, length: int = 1000, seed: int = 0):
    """One `length`-step episode of random states and actions with the right shapes."""
    from gac.data.demos import Demonstrations

    gen = torch.Generator().manual_seed(seed)
    obs = torch.randn(length + 1, obs_dim, generator=gen)
    action = torch.rand(length + 1, action_dim, generator=gen) * 2 - 1
    return Demonstrations(
        env_name="synthetic",
        obs=obs[:-1],
        action=action[:-1],
        reward=torch.zeros(length),
        next_obs=obs[1:],
        next_action=action[1:],
        discount=torch.ones(length),
        episode_lengths=torch.tensor([length]),
        episode_returns=torch.zeros(1, dtype=torch.float64),
        metadata={},
    )


def random_replay(obs_dim: int, action_dim: int, num: int = 5000, seed: int = 0):
    from gac.data.replay import ReplayBuffer

    rng = np.random.default_rng(seed)
    replay = ReplayBuffer((obs_dim,), action_dim, num)
    for _ in range(num):
        replay.add(
            rng.standard_normal(obs_dim).astype(np.float32),
            rng.uniform(-1, 1, action_dim).astype(np.float32),
            float(rng.uniform()),
            rng.standard_normal(obs_dim).astype(np.float32),
            1.0,
        )
    return replay


def score_cfg(hidden_dim: int) -> dict[str, Any]:
    return {
        "name": "learned",
        "hidden_dim": hidden_dim,
        "hidden_depth": 2,
        "lr_q_gradient": 3e-4,
        "alpha_g": 0.005,
        "num_q_updates": 1,
        "batch_size": BATCH,
        "use_score_net": False,
        "num_indicators": 2,
        "reward_grad": "auto",
        "discount": 0.99,
    }


def make_agents(obs_dim: int, action_dim: int, score_hidden: list[int]) -> dict[str, Any]:
    from gac.algos.airl import AIRL
    from gac.algos.bc import BC
    from gac.algos.dac import DAC
    from gac.algos.gac import GAC
    from gac.algos.gcl import GCL
    from gac.algos.sac import SAC

    demos = synthetic_demos(obs_dim, action_dim)
    shape = [obs_dim]
    agents: dict[str, Any] = {
        "sac": SAC(shape, action_dim, **SAC_CPU),
        "bc": BC(shape, action_dim, demos, batch_size=BATCH),
        "dac": DAC(shape, action_dim, demos, sac=SAC_CPU),
        "airl": AIRL(shape, action_dim, demos, sac=SAC_CPU),
        "gcl": GCL(shape, action_dim, demos, sac=SAC_CPU),
    }
    for width in score_hidden:  # the authors' cadence: a reward step every 20 env steps
        agents[f"gac (g {width}x2)"] = GAC(
            shape, action_dim, demos, sac=SAC_CPU, score=score_cfg(width),
            reward_lr=1e-5, reward_update_every_steps=20,
        )  # fmt: skip
    return agents


def time_agent(agent: Any, replay, num_updates: int, obs_dim: int) -> float:
    """Seconds per env step of `act` + `update` (best of two halves of `num_updates`)."""
    rng = np.random.default_rng(0)
    obs = np.zeros(obs_dim, np.float32)
    batches = [replay.sample(BATCH, rng) for _ in range(num_updates)]
    for step in range(5):  # warm-up
        agent.act(obs, eval_mode=False)
        agent.update(batches[step], step)
    best = float("inf")
    half = num_updates // 2
    for start in (0, half):
        t0 = time.perf_counter()
        for step in range(start, start + half):
            agent.act(obs, eval_mode=False)
            agent.update(batches[step], step)
        best = min(best, (time.perf_counter() - t0) / half)
    return best


def hot_spots(repeats: int = 20) -> list[dict[str, Any]]:
    """Per-sample reward Jacobian (closed form, torch.func) and one Eq. 4 step, per task size."""
    from gac.score.learner import ScoreLearner
    from gac.score.networks import RewardMLP
    from gac.score.reward_grad import func_per_sample_grad, num_params, per_sample_reward_grad

    rows = []
    for task, (obs_dim, action_dim) in {
        "cartpole_swingup": (5, 1),
        "quadruped_run": (78, 12),
    }.items():
        net = RewardMLP(obs_dim, action_dim)
        obs, action = torch.randn(2 * BATCH, obs_dim), torch.rand(2 * BATCH, action_dim)

        def best_of(fn) -> float:
            fn()
            times = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                fn()
                times.append(time.perf_counter() - t0)
            return min(times)

        row: dict[str, Any] = {"task": task, "dim_theta": num_params(net)}
        row["jacobian_closed_ms"] = 1e3 * best_of(partial(per_sample_reward_grad, net, obs, action))
        row["jacobian_func_ms"] = 1e3 * best_of(partial(func_per_sample_grad, net, obs, action))
        grad = per_sample_reward_grad(net, obs, action)
        from gac.data.batches import TransitionBatch

        batch = TransitionBatch(
            obs, action, torch.zeros(2 * BATCH, 1), obs, torch.ones(2 * BATCH, 1)
        )
        for width in (256, 1024):
            learner = ScoreLearner(
                obs_dim, action_dim, row["dim_theta"], 0.99, hidden_dim=width,
                use_score_net=False, num_indicators=2,
            )  # fmt: skip
            ids = torch.arange(2 * BATCH) % 2
            row[f"eq4_step_{width}_ms"] = 1e3 * best_of(
                partial(learner.update_q_gradient, batch, action, grad, indicator=ids)
            )
        rows.append(row)
    return rows


def markdown(per_step: dict[str, float], spots: list[dict[str, Any]]) -> str:
    sac = per_step["sac"]
    lines = [
        "### Imitation algorithms: cost per env step (act + update), cpu preset, batch 256, "
        "1 thread, cartpole_swingup shapes",
        "",
        "| algorithm | ms / step | x SAC |",
        "|---|---|---|",
    ]
    lines += [f"| {k} | {1e3 * v:.2f} | {v / sac:.2f} |" for k, v in per_step.items()]
    lines += [
        "",
        "Hot spots (learner + expert batch of 2 x 256): per-sample reward Jacobian and one "
        "Eq. 4 step of the indicator Q-gradient network",
        "",
        "| task | dim theta | Jacobian closed form ms | Jacobian torch.func ms "
        "| Eq. 4 step 256x2 ms | Eq. 4 step 1024x2 ms |",
        "|---|---|---|---|---|---|",
    ]
    for r in spots:
        lines.append(
            f"| {r['task']} | {r['dim_theta']} | {r['jacobian_closed_ms']:.2f} | "
            f"{r['jacobian_func_ms']:.2f} | {r['eq4_step_256_ms']:.2f} | "
            f"{r['eq4_step_1024_ms']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=200)
    parser.add_argument("--score-hidden", type=int, nargs="+", default=[256, 1024])
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv if argv is not None else [])
    torch.set_num_threads(1)
    torch.manual_seed(0)
    obs_dim, action_dim = 5, 1
    replay = random_replay(obs_dim, action_dim)
    per_step = {
        name: time_agent(agent, replay, args.updates, obs_dim)
        for name, agent in make_agents(obs_dim, action_dim, args.score_hidden).items()
    }
    spots = hot_spots()
    result = {
        "machine": platform.processor() or platform.machine(),
        "torch": torch.__version__,
        "updates": args.updates,
        "seconds_per_step": per_step,
        "ratio_to_sac": {k: v / per_step["sac"] for k, v in per_step.items()},
        "hot_spots": spots,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "algos.json").write_text(json.dumps(result, indent=2))
    (args.out / "algos.md").write_text(markdown(per_step, spots))
    print(markdown(per_step, spots))
    return result


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
