"""Is a learned reward safe to re-optimise? Its values beside the env's true reward on several
behaviours: the expert's demonstrations, rollouts of a random and a do-nothing policy (and the
shipped expert where there is one), and the replay buffers of runs that optimised it.

    python -m gac.commands.reward_probe --source <run with reward.pt> [--replay <run dir> ...] --out <json>

    python -m gac.commands.reward_probe --source <run> --reward 60000 210000 --replay <re-optimisations ...> \
        --replay-last 0 --out <json>     # two of the run's snapshots, on whole replays, pooled

A reward that gives a run's replay (what SAC found by maximising it) as much as the demonstrations
while the true reward there is low has been exploited: re-optimising it from scratch (Table 3's
transfer) finds behaviour it mis-rates. Each entry: the mean learned and true reward per step,
their Pearson and Spearman (rank) correlations over the steps, and the mean learned reward in
bands of the true one (`TRUE_BANDS`): on the whole replay of a from-scratch re-optimisation
(`--replay-last 0`), what a fresh learner is paid at each stage on its way to the expert. With
two replays or more, `pooled replays` is the same over all of them. For the demonstrations,
`eq7_weight_by_true` is the share of Eq. 7's weight at x0 (gamma^t from each episode's start)
in each band: how much of the reward's fit is to the demonstrations' start-up.
"""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from gac.algos.transfer import load_source_reward, source_config
from gac.commands.transfer_run import source_reward_file
from gac.data.demos import load_demonstrations
from gac.envs.dmc import action_dim, make_env, obs_shape
from gac.envs.rollout import run_episode
from gac.errors import UserError
from gac.experts import load_expert_policy, resolve_recorded_file
from gac.report.stats import correlation
from gac.run.checkpoint import CheckpointError, atomic_write_json, load_checkpoint
from gac.run.run_dir import REWARD_FILE, checkpoint_dir, checkpoint_path

Policy = Callable[[np.ndarray], np.ndarray]
# Bands of the true per-step reward in which the learned one is averaged (DMC rewards are in [0, 1]).
TRUE_BANDS = (0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0)


def average_ranks(values: np.ndarray) -> np.ndarray:
    """Ranks 0..N-1 of `values`, ties sharing their mean rank (Spearman's convention)."""
    _, inverse, counts = np.unique(values, return_inverse=True, return_counts=True)
    upper = np.cumsum(counts) - 1.0
    return (upper - (counts - 1) / 2.0)[inverse.reshape(-1)]


def band_masks(true: np.ndarray, bands: tuple[float, ...]) -> list[tuple[float, float, np.ndarray]]:
    """(lo, hi, mask of the steps whose true reward lies in `[lo, hi)`) per band, the last closed."""
    out = []
    for i, (lo, hi) in enumerate(itertools.pairwise(bands)):
        last = i == len(bands) - 2
        out.append((lo, hi, (true >= lo) & ((true <= hi) if last else (true < hi))))
    return out


def learned_by_true_band(
    learned: np.ndarray, true: np.ndarray, bands: tuple[float, ...] = TRUE_BANDS
) -> list[dict[str, Any]]:
    """The mean learned reward of the steps whose true reward lies in each band `[lo, hi)` (the
    last band closed), with their count (`learned` None for an empty band)."""
    return [
        {
            "true": [lo, hi],
            "learned": float(learned[mask].mean()) if mask.any() else None,
            "num_steps": int(mask.sum()),
        }
        for lo, hi, mask in band_masks(true, bands)
    ]


def discounted_weight_by_true_band(
    true: np.ndarray,
    episode_lengths: np.ndarray,
    gamma: float,
    bands: tuple[float, ...] = TRUE_BANDS,
) -> list[dict[str, Any]]:
    """The share of Eq. 7's weight at x0 on each band of the true reward: each demonstration's
    step t weighs gamma^t (g_E at x0 is the discounted sum of grad r from the episode's start),
    normalised over all steps. A large share on low bands means Eq. 7 at x0 mostly fits the
    demonstrations' start-up transient, not the behaviour they settle into."""
    true = np.asarray(true, np.float64).reshape(-1)
    lengths = np.asarray(episode_lengths, np.int64).reshape(-1)
    if lengths.sum() != true.size:
        raise ValueError(f"episode lengths sum to {lengths.sum()}, but there are {true.size} steps")
    weight = np.concatenate([gamma ** np.arange(n, dtype=np.float64) for n in lengths])
    weight /= weight.sum()
    return [
        {"true": [lo, hi], "weight": float(weight[mask].sum())}
        for lo, hi, mask in band_masks(true, bands)
    ]


def summary(learned: np.ndarray, true: np.ndarray, obs: np.ndarray | None = None) -> dict[str, Any]:
    """Mean learned and true reward per step, their Pearson and Spearman correlations (NaN if
    either is constant), the learned reward by band of the true one (`learned_by_true_band`)
    and, given `obs` `[N, D]`, the mean observation (where the behaviour is: e.g. the walker's
    torso height is its observation 14)."""
    learned, true = np.asarray(learned, np.float64), np.asarray(true, np.float64)
    out: dict[str, Any] = {
        "learned": float(learned.mean()),
        "true": float(true.mean()),
        "corr": correlation(learned, true),
        "spearman": correlation(average_ranks(learned), average_ranks(true)),
        "num_steps": int(learned.size),
        "learned_by_true": learned_by_true_band(learned, true),
    }
    if obs is not None:
        out["obs_mean"] = np.asarray(obs, np.float64).mean(axis=0).round(4).tolist()
    return out


def learned_reward(reward: nn.Module, obs: np.ndarray, action: np.ndarray) -> np.ndarray:
    """r_theta(x, a) for rows of `obs` `[N, D]` and `action` `[N, A]`, `[N]`."""
    with torch.no_grad():
        out = reward(torch.as_tensor(obs, dtype=torch.float32), torch.as_tensor(action).float())
    return out.numpy()


def rollout(env_cfg: dict[str, Any], policy: Policy, num_steps: int, seed: int):
    """`(obs [T, D], action [T, A], reward [T])` of `policy` for `num_steps` steps from a reset
    of the env, resetting it whenever an episode ends."""
    env = make_env(env_cfg["domain"], env_cfg["task"], seed, perturb=env_cfg.get("perturb"))
    obs, actions, rewards = [], [], []
    while len(actions) < num_steps:
        episode = run_episode(env, policy, max_steps=num_steps - len(actions))
        obs += episode.obs[:-1]
        actions += episode.action
        rewards += episode.reward
    return np.stack(obs), np.stack(actions), np.asarray(rewards)


def probe_policies(env_name: str, num_actions: int, seed: int) -> dict[str, Policy]:
    """The behaviours probed in the env: uniform random actions, zero actions, and the shipped
    expert's mean action where the env has one."""
    rng = np.random.default_rng(seed)
    policies: dict[str, Policy] = {
        "random": lambda obs: rng.uniform(-1.0, 1.0, num_actions),
        "zero": lambda obs: np.zeros(num_actions),
    }
    try:
        expert = load_expert_policy(env_name)
    except UserError:  # no shipped expert for this env
        return policies
    policies["shipped expert"] = expert.act
    return policies


def replay_transitions(run_dir: Path, last: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The last `last` transitions of a run's replay buffer (its final or latest checkpoint;
    `last=0`: all it holds), oldest first: obs, action and the true reward the env gave."""
    ckpt = checkpoint_path(run_dir)
    if ckpt is None:
        raise CheckpointError(f"no checkpoint in {checkpoint_dir(run_dir)}")
    replay = load_checkpoint(ckpt)["replay"]
    size, nxt, capacity = int(replay["size"]), int(replay["next"]), int(replay["capacity"])
    count = size if last <= 0 else min(last, size)
    index = (nxt - 1 - np.arange(count)[::-1]) % capacity  # oldest first
    pick = [np.asarray(replay[k])[index] for k in ("obs", "action", "reward")]
    return pick[0], pick[1], pick[2].reshape(-1)


def probe(
    source: Path,
    replays: list[Path],
    num_steps: int = 1000,
    last: int = 5000,
    seed: int = 0,
    reward: str | None = None,
) -> dict[str, Any]:
    """The probe of `source`'s reward (see the module docstring) as a JSON-ready dict; `reward`:
    one of its snapshots by step, or a reward file (`gac-transfer reward=`'s forms; None: its
    `reward.pt`). `num_steps`: each probe policy's rollout length (0: no policy rollouts)."""
    if num_steps < 0:
        raise UserError(f"the rollout length must be >= 0 (0: no policy rollouts); got {num_steps}")
    cfg = source_config(source)
    env_cfg = cfg["env"]
    env = make_env(env_cfg["domain"], env_cfg["task"], seed)
    reward_file = None if reward is None else source_reward_file(Path(source), reward)
    net = load_source_reward(source, obs_shape(env)[0], action_dim(env), reward_file)
    demos = load_demonstrations(resolve_recorded_file(cfg["demos"]))
    results = {
        "demonstrations": summary(
            learned_reward(net, demos.obs.numpy(), demos.action.numpy()),
            demos.reward.numpy(),
            demos.obs.numpy(),
        )
    }
    gamma = float(cfg["algo"]["dmc"]["sac"]["discount"])
    results["demonstrations"]["eq7_weight_by_true"] = discounted_weight_by_true_band(
        demos.reward.numpy(), demos.episode_lengths.numpy(), gamma
    )
    policies = probe_policies(env_cfg["name"], action_dim(env), seed) if num_steps else {}
    for name, policy in policies.items():
        obs, action, true = rollout(env_cfg, policy, num_steps, seed)
        results[f"{name} policy ({env_cfg['name']})"] = summary(
            learned_reward(net, obs, action), true, obs
        )
    pooled: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for run in replays:
        obs, action, true = replay_transitions(run, last)
        pooled.append((learned_reward(net, obs, action), true, obs))
        results[f"replay of {run}"] = summary(*pooled[-1])
    if len(pooled) > 1:
        learned, true, obs = (np.concatenate(parts) for parts in zip(*pooled, strict=True))
        results["pooled replays"] = summary(learned, true, obs)
    return {
        "source": str(source),
        "source_algo": cfg["algo"]["name"],
        "env": env_cfg["name"],
        "reward_file": None if reward_file is None else str(reward_file),
        "protocol": {"rollout_steps": num_steps, "replay_last": last, "seed": seed},
        "results": results,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", type=Path, nargs="+", required=True, help="runs with reward.pt")
    parser.add_argument("--replay", type=Path, nargs="*", default=[], help="runs to read replay of")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--rollout-steps", type=int, default=1000, help="0: no policy rollouts")
    parser.add_argument("--replay-last", type=int, default=5000, help="0: the whole replay")
    parser.add_argument(
        "--reward", nargs="*", default=[None], help="each source's snapshots (steps) or files"
    )
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    doc = [
        probe(s, args.replay, args.rollout_steps, args.replay_last, reward=r)
        for s in args.source
        for r in args.reward
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(args.out, doc)
    for entry in doc:
        print(
            entry["source_algo"],
            entry["reward_file"] or REWARD_FILE,
            {k: round(v["learned"], 3) for k, v in entry["results"].items()},
        )


if __name__ == "__main__":
    main()
