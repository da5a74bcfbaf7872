"""SAC throughput, gac vs Stable-Baselines3, side by side (`make bench`, or
`python -m bench.bench_sac [--task cartpole_swingup] [--repeats 3]`).

Same dm_control task through the same observation wrapper (`gac.envs.dmc.make_env`, states),
same network sizes, batch and SAC settings for both libraries, one torch thread each:
  - env steps/s: the wrapper chain alone, uniform random actions (shared by both libraries);
  - SAC updates/s for each preset (`cpu`: 256x2, batch 256; `paper`: 1024x2, batch 1024):
    gac `SAC.update` on replay batches vs SB3 `SAC.train(gradient_steps=K)`, both sampling
    from a replay filled with the same random transitions;
  - training-loop steps/s (`cpu` preset): act + env step + replay add + one update per step,
    gac's `DMCWorkspace` loop vs SB3 `learn()`.
Measurements alternate gac and SB3 `--repeats` times and keep the best of each (the machine is
shared, so the best is the least disturbed); every repeat is in the JSON. SB3 is a benchmark-only extra
(`pip install stable-baselines3`); without it the SB3 columns are empty.
Results: bench/results/sac.json and bench/results/sac.md.
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from gac.run.provenance import cpu_info

RESULTS = Path(__file__).resolve().parent / "results"
PRESETS = {
    "cpu": {"hidden_dim": 256, "batch_size": 256, "lr": 3e-4, "num_updates": 300},
    "paper": {"hidden_dim": 1024, "batch_size": 1024, "lr": 1e-4, "num_updates": 30},
}
FILL = 5000  # random transitions in the replay before timing updates


def _domain_task(name: str) -> tuple[str, str]:
    from omegaconf import OmegaConf

    cfg = OmegaConf.load(Path(__file__).resolve().parents[1] / "conf" / "env" / f"{name}.yaml")
    return str(cfg.domain), str(cfg.task)


def env_steps_per_second(task: str, num_steps: int = 3000) -> float:
    from gac.envs.dmc import make_env

    env = make_env(*_domain_task(task), seed=0)
    rng = np.random.default_rng(0)
    dim = env.action_spec().shape[0]
    time_step = env.reset()
    start = time.perf_counter()
    for _ in range(num_steps):
        time_step = env.step(rng.uniform(-1, 1, size=dim).astype(np.float32))
        if time_step.last():
            time_step = env.reset()
    return num_steps / (time.perf_counter() - start)


def _random_transitions(task: str, num: int):
    from gac.envs.dmc import make_env

    env = make_env(*_domain_task(task), seed=0)
    rng = np.random.default_rng(0)
    dim = env.action_spec().shape[0]
    out = []
    time_step = env.reset()
    for _ in range(num):
        action = rng.uniform(-1, 1, size=dim).astype(np.float32)
        next_step = env.step(action)
        out.append((time_step.observation, action, next_step.reward, next_step.observation))
        time_step = env.reset() if next_step.last() else next_step
    return out, env


def gac_updates_per_second(task: str, preset: dict[str, Any]) -> float:
    from gac.algos.sac import SAC
    from gac.data.replay import ReplayBuffer

    transitions, env = _random_transitions(task, FILL)
    obs_dim, action_dim = env.observation_spec().shape[0], env.action_spec().shape[0]
    replay = ReplayBuffer((obs_dim,), action_dim, capacity=FILL)
    for obs, action, reward, next_obs in transitions:
        replay.add(obs, action, reward, next_obs, 1.0)
    agent = SAC((obs_dim,), action_dim, hidden_dim=preset["hidden_dim"], lr=preset["lr"])
    rng = np.random.default_rng(0)
    for step in range(3):  # warm-up (allocations, Adam state)
        agent.update(replay.sample(preset["batch_size"], rng), step)
    n = preset["num_updates"]
    start = time.perf_counter()
    for step in range(n):
        agent.update(replay.sample(preset["batch_size"], rng), step)
    return n / (time.perf_counter() - start)


def _gym_env(env):
    """gymnasium view of a gac dm_env chain (benchmark-only; a time limit is a truncation)."""
    import gymnasium as gym

    class DMEnvAdapter(gym.Env):
        def __init__(self) -> None:
            self.observation_space = gym.spaces.Box(
                -np.inf, np.inf, env.observation_spec().shape, np.float32
            )
            self.action_space = gym.spaces.Box(-1.0, 1.0, env.action_spec().shape, np.float32)

        def reset(self, seed=None, options=None):
            return env.reset().observation, {}

        def step(self, action):
            ts = env.step(action)
            terminated = bool(ts.last() and ts.discount == 0.0)
            truncated = bool(ts.last() and not terminated)
            return ts.observation, float(ts.reward), terminated, truncated, {}

    return DMEnvAdapter()


def _sb3_model(task: str, preset: dict[str, Any], learning_starts: int):
    from stable_baselines3 import SAC as SB3SAC

    from gac.envs.dmc import make_env

    env = _gym_env(make_env(*_domain_task(task), seed=0))
    return SB3SAC(
        "MlpPolicy",
        env,
        learning_rate=preset["lr"],
        buffer_size=1_000_000,
        learning_starts=learning_starts,
        batch_size=preset["batch_size"],
        tau=0.005,
        gamma=0.99,
        train_freq=1,
        gradient_steps=1,
        ent_coef="auto_0.1",
        target_update_interval=2,
        policy_kwargs={"net_arch": [preset["hidden_dim"]] * 2},
        device="cpu",
        seed=0,
        verbose=0,
    )


def sb3_updates_per_second(task: str, preset: dict[str, Any]) -> float | None:
    try:
        model = _sb3_model(task, preset, learning_starts=FILL)
    except ImportError:
        return None
    model.learn(total_timesteps=FILL)  # random actions only: fills the replay
    model.train(gradient_steps=3, batch_size=preset["batch_size"])  # warm-up
    n = preset["num_updates"]
    start = time.perf_counter()
    model.train(gradient_steps=n, batch_size=preset["batch_size"])
    return n / (time.perf_counter() - start)


def gac_loop_steps_per_second(task: str, num_steps: int, seed_steps: int) -> float:
    from hydra import compose, initialize_config_dir

    from gac.workspace import make_workspace

    conf = str(Path(__file__).resolve().parents[1] / "conf")
    with initialize_config_dir(config_dir=conf, version_base="1.3"):
        cfg = compose(
            config_name="train",
            overrides=[
                f"env={task}",
                "algo=sac",
                "rl=cpu",
                f"num_steps={num_steps}",
                f"rl.seed_steps={seed_steps}",
                f"rl.eval_every_steps={10 * num_steps}",
                f"rl.checkpoint_every_steps={10 * num_steps}",
                "progress=false",
            ],
        )
    with tempfile.TemporaryDirectory() as run_dir:
        ws = make_workspace(cfg, run_dir)
        ws.run_eval = lambda num_episodes, step: {}  # time the loop, not the final evaluation
        start = time.perf_counter()
        ws.train()
        return num_steps / (time.perf_counter() - start)


def sb3_loop_steps_per_second(task: str, num_steps: int, seed_steps: int) -> float | None:
    try:
        model = _sb3_model(task, PRESETS["cpu"], learning_starts=seed_steps)
    except ImportError:
        return None
    start = time.perf_counter()
    model.learn(total_timesteps=num_steps)
    return num_steps / (time.perf_counter() - start)


def _best(values: list[float | None]) -> float | None:
    values = [v for v in values if v is not None]
    return max(values) if values else None


def run(task: str, repeats: int, loop_steps: int) -> dict[str, Any]:
    torch.set_num_threads(1)
    results: dict[str, Any] = {
        "task": task,
        "torch_threads": 1,
        "repeats": repeats,
        "machine": platform.processor() or platform.machine(),
        "cpu": cpu_info(),
    }
    try:
        import stable_baselines3

        results["sb3_version"] = stable_baselines3.__version__
    except ImportError:
        results["sb3_version"] = None
    results["env_steps_per_second"] = _best([env_steps_per_second(task) for _ in range(repeats)])
    for name, preset in PRESETS.items():
        gac, sb3 = [], []
        for _ in range(repeats):
            gac.append(gac_updates_per_second(task, preset))
            sb3.append(sb3_updates_per_second(task, preset))
        results[f"{name}/updates_per_second"] = {
            "gac": _best(gac),
            "sb3": _best(sb3),
            "gac_all": gac,
            "sb3_all": sb3,
        }
    seed_steps = loop_steps // 2
    gac, sb3 = [], []
    for _ in range(repeats):
        gac.append(gac_loop_steps_per_second(task, loop_steps, seed_steps))
        sb3.append(sb3_loop_steps_per_second(task, loop_steps, seed_steps))
    results["cpu/loop_steps_per_second"] = {
        "gac": _best(gac),
        "sb3": _best(sb3),
        "gac_all": gac,
        "sb3_all": sb3,
        "num_steps": loop_steps,
        "seed_steps": seed_steps,
    }
    return results


def to_markdown(results: dict[str, Any]) -> str:
    lines = [
        f"SAC throughput on `{results['task']}` (states), 1 torch thread, best of "
        f"{results['repeats']}; SB3 {results['sb3_version']}.",
        "",
        f"Env steps/s (gac wrapper chain, random actions): {results['env_steps_per_second']:.0f}",
        "",
        "| measure | gac | SB3 | gac / SB3 |",
        "| --- | ---: | ---: | ---: |",
    ]
    for key, label in [
        ("cpu/updates_per_second", "updates/s, `cpu` preset (256x2, batch 256)"),
        ("paper/updates_per_second", "updates/s, `paper` preset (1024x2, batch 1024)"),
        ("cpu/loop_steps_per_second", "train-loop steps/s, `cpu` preset (half seed steps)"),
    ]:
        gac, sb3 = results[key]["gac"], results[key]["sb3"]
        ratio = f"{gac / sb3:.2f}" if sb3 else "n/a"
        sb3_text = f"{sb3:.1f}" if sb3 else "n/a"
        lines.append(f"| {label} | {gac:.1f} | {sb3_text} | {ratio} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="cartpole_swingup")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--loop-steps", type=int, default=2000)
    args = parser.parse_args(argv if argv is not None else [])
    results = run(args.task, args.repeats, args.loop_steps)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "sac.json").write_text(json.dumps(results, indent=2) + "\n")
    (RESULTS / "sac.md").write_text(to_markdown(results))
    print(to_markdown(results))


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
