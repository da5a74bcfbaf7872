"""Pixel throughput: rendering, replay memory and pixel updates (`make bench`, or
`python -m bench.bench_pixels [--task cartpole_swingup_pixels] [--updates 20]`).

Measured on the task's pixel protocol (`conf/env/<task>.yaml`: 84x84x3 frames, 3 stacked,
action repeat 2), one torch thread, uniform random actions:
  - agent steps/s and rendered frames/s of the env alone (`gac.envs.dmc.make_env`);
  - stored bytes per transition and batch-of-256 sampling time of `ReplayBuffer` (obs and
    next_obs stacks whole) against `FrameStackReplay` (each frame once), filled from the same
    episodes;
  - updates/s at the `rl=cpu` sizes (256x2, batch 256) of SAC (critic + encoder, actor,
    random shifts), DAC and GAC (their reward / Q-gradient steps plus SAC's) from pixels,
    on the CPU and, where one is present, on the GPU.
Results: bench/results/pixels.json and bench/results/pixels.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from gac.run.provenance import cpu_info

RESULTS = Path(__file__).resolve().parent / "results"


def _protocol(task: str) -> dict[str, Any]:
    from omegaconf import OmegaConf

    cfg = OmegaConf.load(Path(__file__).resolve().parents[1] / "conf" / "env" / f"{task}.yaml")
    return {k: cfg[k] for k in ("domain", "task", "image_size", "frame_stack", "action_repeat")}


def _env(task: str):
    from gac.envs.dmc import make_env

    p = _protocol(task)
    return make_env(
        p["domain"], p["task"], seed=0, from_pixels=True, action_repeat=p["action_repeat"],
        frame_stack=p["frame_stack"], image_size=p["image_size"],
    )  # fmt: skip


def render_rate(task: str, num_steps: int) -> dict[str, float]:
    """Agent steps/s of the pixel env with random actions, and rendered frames/s (one frame is
    rendered per agent step, after the action repeat)."""
    env = _env(task)
    rng = np.random.default_rng(0)
    dim = env.action_spec().shape[0]
    time_step = env.reset()
    start = time.perf_counter()
    for _ in range(num_steps):
        time_step = env.step(rng.uniform(-1, 1, dim).astype(np.float32))
        if time_step.last():
            time_step = env.reset()
    rate = num_steps / (time.perf_counter() - start)
    return {"agent_steps_per_s": rate, "frames_per_s": rate}


def fill_replays(task: str, num: int, capacity: int):
    """Both replays filled with the same `num` random-action transitions."""
    from gac.data.frame_replay import FrameStackReplay
    from gac.data.replay import ReplayBuffer

    env = _env(task)
    shape = tuple(env.observation_spec().shape)
    dim = env.action_spec().shape[0]
    whole = ReplayBuffer(shape, dim, capacity, obs_dtype=np.uint8)
    frames = FrameStackReplay(shape, dim, capacity, int(_protocol(task)["frame_stack"]))
    rng = np.random.default_rng(0)
    time_step = env.reset()
    for _ in range(num):
        action = rng.uniform(-1, 1, dim).astype(np.float32)
        next_step = env.step(action)
        for replay in (whole, frames):
            replay.add(time_step.observation, action, next_step.reward, next_step.observation, 1.0)
        time_step = env.reset() if next_step.last() else next_step
    return whole, frames, shape, dim


def sample_ms(replay, batch_size: int = 256, repeats: int = 20) -> float:
    rng = np.random.default_rng(1)
    start = time.perf_counter()
    for _ in range(repeats):
        replay.sample(batch_size, rng)
    return 1000 * (time.perf_counter() - start) / repeats


def _pixel_demos(replay, num: int):
    from gac.data.demos import Demonstrations

    batch = replay.sample(num, np.random.default_rng(2))
    return Demonstrations(
        env_name="bench", obs=batch.obs.to(torch.uint8), action=batch.action,
        reward=batch.reward.flatten(), next_obs=batch.next_obs.to(torch.uint8),
        next_action=batch.action, discount=torch.ones(num),
        episode_lengths=torch.tensor([num]), episode_returns=torch.tensor([0.0], dtype=torch.float64),
        metadata={},
    )  # fmt: skip


def make_agent(algo: str, shape, dim: int, demos, device: str):
    from omegaconf import OmegaConf

    from gac.algos.dac import DAC
    from gac.algos.gac import GAC
    from gac.algos.sac import SAC

    sac = {"hidden_dim": 256, "hidden_depth": 2, "augment_pad": 4}
    if algo == "sac":
        return SAC(shape, dim, **sac, device=device)
    if algo == "dac":
        return DAC(shape, dim, demos, sac=sac, device=device)
    score = OmegaConf.to_container(
        OmegaConf.load(Path(__file__).resolve().parents[1] / "conf" / "score" / "learned.yaml")
    )
    score["discount"] = 0.99  # the group's value interpolates the env's gamma
    score.update(hidden_dim=256, batch_size=128, num_indicators=2)  # score=learned_cpu's sizes
    return GAC(shape, dim, demos, sac=sac, score=score, device=device,
               reward_update_every_steps=20)  # fmt: skip


def updates_per_second(agent, replay, device: str, num_updates: int) -> float:
    rng = np.random.default_rng(3)
    batches = [replay.sample(256, rng, device) for _ in range(2)]
    agent.update(batches[0], 0)  # warm-up (allocations, first kernels)
    if device == "cuda":
        torch.cuda.synchronize()
    start = time.perf_counter()
    for step in range(1, num_updates + 1):
        agent.update(batches[step % 2], step)
    if device == "cuda":
        torch.cuda.synchronize()
    return num_updates / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="cartpole_swingup_pixels")
    parser.add_argument("--render-steps", type=int, default=500)
    parser.add_argument("--updates", type=int, default=20)
    args = parser.parse_args(argv if argv is not None else [])
    torch.set_num_threads(1)
    render = render_rate(args.task, args.render_steps)
    whole, frames, shape, dim = fill_replays(args.task, 1000, 10_000)
    frame_bytes = int(np.prod(shape)) // int(_protocol(args.task)["frame_stack"])
    replay = {
        "replay_buffer_bytes_per_transition": 2 * int(np.prod(shape)) + 4 * (dim + 2),
        "frame_replay_bytes_per_transition": float(frames.bytes_per_transition),
        "frame_bytes": frame_bytes,
        "replay_buffer_sample_256_ms": sample_ms(whole),
        "frame_replay_sample_256_ms": sample_ms(frames),
    }
    demos = _pixel_demos(frames, 256)
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
    updates = {
        f"{algo}_{device}": updates_per_second(
            make_agent(algo, shape, dim, demos, device), frames, device, args.updates
        )
        for device in devices
        for algo in ("sac", "dac", "gac")
    }
    result = {
        "task": args.task,
        "protocol": _protocol(args.task),
        "cpu": cpu_info(),
        "machine": {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "torch_threads": 1,
            "gpu": torch.cuda.get_device_name(0) if torch.cuda.is_available() else None,
            "load_average_1min": os.getloadavg()[0],
        },
        "render": render,
        "replay": replay,
        "updates_per_s": updates,
        "updates_timed": args.updates,
    }
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "pixels.json").write_text(json.dumps(result, indent=2) + "\n")
    rows = [f"| {k} | {v:.2f} |" for k, v in updates.items()]
    (RESULTS / "pixels.md").write_text(
        f"# Pixel throughput: {args.task} (1 torch thread, load average "
        f"{result['machine']['load_average_1min']:.1f} at the end)\n\n"
        f"- env: {render['agent_steps_per_s']:.1f} agent steps/s = rendered frames/s (84x84, "
        "action repeat 2)\n"
        f"- replay: {replay['replay_buffer_bytes_per_transition'] / 1024:.1f} KB per transition "
        f"(ReplayBuffer) vs {replay['frame_replay_bytes_per_transition'] / 1024:.1f} KB "
        f"(FrameStackReplay); sampling 256: {replay['replay_buffer_sample_256_ms']:.1f} vs "
        f"{replay['frame_replay_sample_256_ms']:.1f} ms\n\n"
        "| updates/s (batch 256, 256x2, random shifts) | |\n|---|---|\n" + "\n".join(rows) + "\n"
    )
    print((RESULTS / "pixels.md").read_text())
    return result


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
