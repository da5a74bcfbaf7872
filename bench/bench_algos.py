"""Cost per env step of each imitation algorithm against SAC alone (`make bench`, or
`python -m bench.bench_algos [--updates 200] [--score-hidden 256 1024]`).

Same batch (the `cpu` preset: 256x2 SAC, batch 256), one torch thread, a replay of 5000 random
transitions and synthetic 1000-step demonstrations with cartpole_swingup's shapes (D=5, A=1),
so no env is stepped: the numbers are the agents' `act` + `update` per env step, the agents
taking turns so that load on the shared machine hits all of them alike. GAC is timed as the
cpu preset runs it (one indicator Q-gradient network, the SAC batch split into 128 learner +
128 expert rows, a reward step every 20 env steps, SAC's actor every env step) at each
`--score-hidden` width (the cpu preset's 256x2 and the paper's 1024x2); then with 256 rows a
side, with a reward step every env step, and with the `algo.dmc.sac.actor_update_every_steps=4` option of an actor step every 4
env steps. Hot spots, profiled apart: the per-sample reward Jacobian (closed
form vs torch.func) and one Eq. 4 step on 128 + 128 rows, at cartpole's dim theta (513), walker_walk's
(D=24, A=6: 2049) and quadruped_run's (D=78, A=12: 5889), g_psi in float32 and in bf16
(`score.precision`); and SAC against GAC in both precisions with walker_walk's shapes, and
with `score.q_update_every_steps` 2 and 4 (the Eq. 4 step every k env steps).
Results: bench/results/algos.json and bench/results/algos.md.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch

from gac.run.provenance import cpu_info

RESULTS = Path(__file__).resolve().parent / "results"
SAC_CPU = {"hidden_dim": 256, "hidden_depth": 2, "lr": 3e-4}
SAC_WIDE = {**SAC_CPU, "hidden_dim": 1024}  # the paper's 1024x2 actor and critic
WIDE = "(SAC 1024x2)"  # suffix of the agents whose baseline is the wide SAC
BATCH = 256
BF16 = "bfloat16"  # score.precision
WALKER = (24, 6)  # walker_walk's (D, A): dim theta 2049, four times cartpole's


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


def score_cfg(
    hidden_dim: int, rows: int = BATCH // 2, precision: str = "float32", q_every: int = 1
) -> dict[str, Any]:
    """GAC's score group: one indicator network, `rows` learner + `rows` expert rows per step,
    the Eq. 4 step every `q_every` env steps."""
    return {
        "q_update_every_steps": q_every,
        "precision": precision,
        "name": "learned",
        "hidden_dim": hidden_dim,
        "hidden_depth": 2,
        "lr_q_gradient": 3e-4,
        "alpha_g": 0.005,
        "num_q_updates": 1,
        "batch_size": rows,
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
    # GAC as rl=cpu runs it: halves of the SAC batch for g_L and g_E, a reward step every 20 env
    # steps, the SAC actor every env step (as the baselines'); then the full batch on each side,
    # a reward step every env step, and the algo.dmc.sac.actor_update_every_steps=4 option
    variants = [(w, BATCH // 2, 20, 1) for w in score_hidden] + [(score_hidden[0], BATCH, 20, 1)]
    variants += [(score_hidden[0], BATCH // 2, 1, 1), (score_hidden[0], BATCH // 2, 20, 4)]
    for width, rows, every, actor_every in variants:
        name = f"gac (g {width}x2, {rows}+{rows} rows, reward every {every}"
        name += ")" if actor_every == 1 else f", actor every {actor_every})"
        agents[name] = GAC(
            shape, action_dim, demos, sac={**SAC_CPU, "actor_update_every_steps": actor_every},
            score=score_cfg(width, rows), reward_lr=1e-4, reward_update_every_steps=every,
        )  # fmt: skip
    agents[f"gac (g {score_hidden[0]}x2, 128+128 rows, reward every 20, {BF16})"] = GAC(
        shape, action_dim, demos, sac=SAC_CPU, score=score_cfg(score_hidden[0], precision=BF16),
        reward_lr=1e-4, reward_update_every_steps=20,
    )  # fmt: skip
    # the paper's widths: SAC and g_psi both 1024x2, same batch
    agents[f"sac {WIDE}"] = SAC(shape, action_dim, **SAC_WIDE)
    agents[f"gac (g 1024x2, 128+128 rows, reward every 20) {WIDE}"] = GAC(
        shape, action_dim, demos, sac=SAC_WIDE, score=score_cfg(1024), reward_lr=1e-4,
        reward_update_every_steps=20,
    )  # fmt: skip
    return agents


def make_walker_agents(obs_dim: int, action_dim: int) -> dict[str, Any]:
    """SAC and GAC at the cpu preset with walker_walk's shapes, g_psi in float32 and in bf16,
    and with the Eq. 4 step every 2 and every 4 env steps (float32) and every 2 (bf16)."""
    from gac.algos.gac import GAC
    from gac.algos.sac import SAC

    demos, shape = synthetic_demos(obs_dim, action_dim), [obs_dim]
    agents: dict[str, Any] = {"sac": SAC(shape, action_dim, **SAC_CPU)}
    for precision in ("float32", BF16):
        agents[f"gac (g 256x2, 128+128 rows, reward every 20, {precision})"] = GAC(
            shape, action_dim, demos, sac=SAC_CPU, score=score_cfg(256, precision=precision),
            reward_lr=1e-4, reward_update_every_steps=20,
        )  # fmt: skip
    # score.q_update_every_steps: an approximation (docs/score.md)
    for precision, every in (("float32", 2), ("float32", 4), (BF16, 2)):
        agents[f"gac (g 256x2, 128+128 rows, reward every 20, {precision}, g every {every})"] = GAC(
            shape, action_dim, demos, sac=SAC_CPU,
            score=score_cfg(256, precision=precision, q_every=every), reward_lr=1e-4,
            reward_update_every_steps=20,
        )  # fmt: skip
    return agents


def baseline_of(name: str) -> str:
    """The SAC an agent is compared with: the wide one for the paper-width rows."""
    return f"sac {WIDE}" if name.endswith(WIDE) else "sac"


def time_agents(
    agents: dict[str, Any], replay, num_updates: int, obs_dim: int, rounds: int = 4
) -> dict[str, float]:
    """Seconds per env step of `act` + `update` for each agent.

    The agents take turns: `rounds` rounds of `num_updates / rounds` steps each, the best
    round per agent kept, so a burst of load on the shared machine hits all of them alike.
    """
    rng = np.random.default_rng(0)
    obs = np.zeros(obs_dim, np.float32)
    batches = [replay.sample(BATCH, rng) for _ in range(num_updates)]
    chunk = max(num_updates // rounds, 1)
    for agent in agents.values():  # warm-up
        for step in range(5):
            agent.act(obs, eval_mode=False)
            agent.update(batches[step], step)
    best = dict.fromkeys(agents, float("inf"))
    for r in range(rounds):
        for name, agent in agents.items():
            t0 = time.perf_counter()
            for step in range(r * chunk, (r + 1) * chunk):
                agent.act(obs, eval_mode=False)
                agent.update(batches[step % num_updates], step)
            best[name] = min(best[name], (time.perf_counter() - t0) / chunk)
    return best


def hot_spots(repeats: int = 20) -> list[dict[str, Any]]:
    """Per-sample reward Jacobian (closed form, torch.func) and one Eq. 4 step, per task size."""
    from gac.score.learner import ScoreLearner
    from gac.score.networks import RewardMLP
    from gac.score.reward_grad import func_per_sample_grad, num_params, per_sample_reward_grad

    rows = []
    for task, (obs_dim, action_dim) in {
        "cartpole_swingup": (5, 1),
        "walker_walk": WALKER,
        "quadruped_run": (78, 12),
    }.items():
        net = RewardMLP(obs_dim, action_dim)
        obs, action = torch.randn(BATCH, obs_dim), torch.rand(BATCH, action_dim)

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
        row.update(head_floor(row["dim_theta"], 256, best_of))
        grad = per_sample_reward_grad(net, obs, action)
        from gac.data.batches import TransitionBatch

        batch = TransitionBatch(obs, action, torch.zeros(BATCH, 1), obs, torch.ones(BATCH, 1))
        for width in (256, 1024):
            for precision in ("float32", BF16):
                learner = ScoreLearner(
                    obs_dim, action_dim, row["dim_theta"], 0.99, hidden_dim=width,
                    use_score_net=False, num_indicators=2, precision=precision,
                )  # fmt: skip
                ids = torch.arange(BATCH) % 2
                key = f"eq4_step_{width}_ms" + ("" if precision == "float32" else "_bf16")
                row[key] = 1e3 * best_of(
                    partial(learner.update_q_gradient, batch, action, grad, indicator=ids)
                )
        rows.append(row)
    return rows


def head_floor(dim_theta: int, width: int, best_of: Callable[[Callable], float]) -> dict:
    """The float32 matmuls an Eq. 4 step cannot skip at its dim-theta output layer, timed alone
    (best of the repeats): the online and target forward passes (rows x width @ width x dim
    theta) and the backward pass's weight and input gradients. Their sum is a floor on the
    step; GAC per env step cannot cost less than SAC's step plus it."""
    hidden, weight = torch.randn(BATCH, width), torch.randn(width, dim_theta)
    upstream = torch.randn(BATCH, dim_theta)
    forward = best_of(lambda: hidden @ weight)
    weight_grad = best_of(lambda: hidden.T @ upstream)
    input_grad = best_of(lambda: upstream @ weight.T)
    seconds = 2 * forward + weight_grad + input_grad
    return {
        f"eq4_head_floor_{width}_ms": 1e3 * seconds,
        "matmul_gflops": 4 * 2 * BATCH * width * dim_theta / seconds / 1e9,
    }


def step_table(title: str, per_step: dict[str, float]) -> list[str]:
    """Markdown rows of ms per env step and the ratio to the same-width SAC."""
    lines = [f"### {title}", "", "| algorithm | ms / step | x SAC (same widths) |", "|---|---|---|"]
    return lines + [
        f"| {k} | {1e3 * v:.2f} | {v / per_step[baseline_of(k)]:.2f} |" for k, v in per_step.items()
    ]


def markdown(
    per_step: dict[str, float], walker: dict[str, float], spots: list[dict[str, Any]]
) -> str:
    head = "Imitation algorithms: cost per env step (act + update), cpu preset, batch 256, 1 thread"
    lines = step_table(f"{head}, cartpole_swingup shapes", per_step) + [""]
    lines += step_table(f"{head}, walker_walk shapes (dim theta 2049)", walker)
    lines += [
        "",
        f"Hot spots ({BATCH // 2} learner + {BATCH // 2} expert rows): per-sample reward "
        "Jacobian and one Eq. 4 step of the indicator Q-gradient network",
        "",
        "| task | dim theta | Jacobian closed form ms | Jacobian torch.func ms "
        "| Eq. 4 step 256x2 ms | its output layer's matmuls alone ms (GFLOP/s) | bf16 "
        "| Eq. 4 step 1024x2 ms | bf16 |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in spots:
        floor = r.get("eq4_head_floor_256_ms")
        lines.append(
            f"| {r['task']} | {r['dim_theta']} | {r['jacobian_closed_ms']:.2f} | "
            f"{r['jacobian_func_ms']:.2f} | {r['eq4_step_256_ms']:.2f} | "
            + ("-" if floor is None else f"{floor:.2f} ({r['matmul_gflops']:.0f})")
            + f" | {r['eq4_step_256_ms_bf16']:.2f} | {r['eq4_step_1024_ms']:.2f} | "
            f"{r['eq4_step_1024_ms_bf16']:.2f} |"
        )
    lines += ["", *gac_floor_lines(walker, spots)]
    return "\n".join(lines) + "\n"


def gac_floor_lines(walker: dict[str, float], spots: list[dict[str, Any]]) -> list[str]:
    """The floor of float32 GAC / SAC per step on walker: (SAC's step + the Eq. 4 output
    layer's matmuls alone) / SAC's step, one Eq. 4 step per env step, as GAC takes it."""
    spot = next((r for r in spots if r["task"] == "walker_walk"), None)
    if spot is None or "eq4_head_floor_256_ms" not in spot or "sac" not in walker:
        return []
    sac_ms = 1e3 * walker["sac"]
    floor = (sac_ms + spot["eq4_head_floor_256_ms"]) / sac_ms
    return [
        f"Floor on walker, float32, g 256 wide: SAC's {sac_ms:.2f} ms + the Eq. 4 output layer's "
        f"matmuls alone {spot['eq4_head_floor_256_ms']:.2f} ms = **{floor:.2f}x SAC** per env "
        "step for any GAC that computes the same Eq. 4 step every env step in float32 here."
    ]


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=400)
    parser.add_argument("--score-hidden", type=int, nargs="+", default=[256, 1024])
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv if argv is not None else [])
    torch.set_num_threads(1)
    torch.manual_seed(0)
    obs_dim, action_dim = 5, 1
    replay = random_replay(obs_dim, action_dim)
    agents = make_agents(obs_dim, action_dim, args.score_hidden)
    per_step = time_agents(agents, replay, args.updates, obs_dim)
    walker = time_agents(make_walker_agents(*WALKER), random_replay(*WALKER), args.updates, 24)
    spots = hot_spots()
    result = {
        "machine": platform.processor() or platform.machine(),
        "cpu": cpu_info(),
        "torch": torch.__version__,
        "updates": args.updates,
        "seconds_per_step": per_step,
        "ratio_to_sac": {k: v / per_step[baseline_of(k)] for k, v in per_step.items()},
        "walker_walk_seconds_per_step": walker,
        "walker_walk_ratio_to_sac": {k: v / walker["sac"] for k, v in walker.items()},
        "hot_spots": spots,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "algos.json").write_text(json.dumps(result, indent=2))
    (args.out / "algos.md").write_text(markdown(per_step, walker, spots))
    print(markdown(per_step, walker, spots))
    return result


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
