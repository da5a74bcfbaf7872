"""Does `score.precision=auto` pick the faster precision on this CPU? (`make bench`, or
`python -m bench.bench_precision [--repeats 5] [--rows 128]`).

For the Q-gradient network g_psi at GAC's CPU width (256 x 2, one indicator network, `rows`
learner + `rows` expert rows) and the reward sizes of cartpole_swingup, walker_walk and
quadruped_run, it times one Eq. 4 step (`ScoreLearner.update_q_gradient`) in float32, in
bfloat16, and in what `auto` resolves to on this CPU (`gac.score.precision.resolve_precision`,
which times the output layer alone), and reports auto's step over the faster of the two: 1.00
when auto picked the faster, above 1 when it picked the slower. bf16 is fast only on CPUs with
native bf16 (AVX512-BF16, AMX); elsewhere its matmuls are emulated and auto must keep float32.

Results are kept per CPU: `bench/results/precision.json` maps a CPU's description (model,
flags, torch's capability) to its rows, so a run on another kind of machine adds its rows beside
the earlier ones instead of replacing them; `precision.md` tables every CPU measured.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import torch

from gac.run.provenance import cpu_info

RESULTS = Path(__file__).resolve().parent / "results"
TASKS = {"cartpole_swingup": (5, 1), "walker_walk": (24, 6), "quadruped_run": (78, 12)}
WIDTH = 256


def interleaved_best_ms(fns: dict[str, Callable[[], Any]], repeats: int) -> dict[str, float]:
    """Best of `repeats` timed calls (ms) of each function, after one untimed call each, the
    functions taking turns so that the machine's noise falls on all of them alike."""
    for fn in fns.values():
        fn()
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - start)
    return {name: 1e3 * seconds for name, seconds in best.items()}


def cpu_key(cpu: dict[str, Any]) -> str:
    """`<model> [<flags>] <torch capability>`: one entry per kind of CPU."""
    flags = ",".join(cpu.get("flags") or [])
    return f"{cpu.get('model')} [{flags}] {cpu.get('torch_capability')}"


def measure_task(task: str, rows: int, repeats: int) -> dict[str, Any]:
    """One task's Eq. 4 step in each precision and in auto's pick."""
    from gac.data.batches import TransitionBatch
    from gac.score.learner import ScoreLearner
    from gac.score.networks import RewardMLP
    from gac.score.precision import measured_choices
    from gac.score.reward_grad import num_params, per_sample_reward_grad

    obs_dim, action_dim = TASKS[task]
    batch_size = 2 * rows
    gen = torch.Generator().manual_seed(0)
    obs = torch.randn(batch_size, obs_dim, generator=gen)
    action = torch.rand(batch_size, action_dim, generator=gen) * 2 - 1
    reward = RewardMLP(obs_dim, action_dim)
    grad = per_sample_reward_grad(reward, obs, action)
    batch = TransitionBatch(obs, action, torch.zeros(batch_size, 1), obs, torch.ones(batch_size, 1))
    ids = torch.arange(batch_size) % 2
    row: dict[str, Any] = {"task": task, "dim_theta": num_params(reward), "rows": rows}
    steps = {}
    for precision in ("float32", "bfloat16", "auto"):
        learner = ScoreLearner(
            obs_dim, action_dim, row["dim_theta"], 0.99, hidden_dim=WIDTH,
            use_score_net=False, num_indicators=2, precision=precision,
        )  # fmt: skip
        if precision == "auto":
            row["auto_picks"] = learner.precision
        steps[precision] = partial(learner.update_q_gradient, batch, action, grad, indicator=ids)
    for precision, ms in interleaved_best_ms(steps, repeats).items():
        row[f"{precision}_ms"] = ms
    faster = min(row["float32_ms"], row["bfloat16_ms"])
    row["auto_over_faster"] = row["auto_ms"] / faster
    row["picked_the_faster"] = row["auto_picks"] == (
        "float32" if row["float32_ms"] <= row["bfloat16_ms"] else "bfloat16"
    )
    row["auto_measured"] = measured_choices()
    return row


def markdown(results: dict[str, Any]) -> str:
    lines = [
        "### `score.precision=auto` against float32 and bfloat16: one Eq. 4 step of g_psi "
        f"({WIDTH} x 2), 1 thread, per CPU",
        "",
        "| CPU | native bf16 | task | dim theta | float32 ms | bfloat16 ms | auto picks | "
        "auto ms | auto / faster |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for key, entry in sorted(results.items()):
        for row in entry["rows"]:
            lines.append(
                f"| {key} | {entry['cpu'].get('native_bf16')} | {row['task']} | "
                f"{row['dim_theta']} | {row['float32_ms']:.2f} | {row['bfloat16_ms']:.2f} | "
                f"{row['auto_picks']} | {row['auto_ms']:.2f} | {row['auto_over_faster']:.2f} |"
            )
    lines += [
        "",
        "auto times the output layer's forward and backward once per process and size and "
        "takes bf16 only where it measures faster; 'auto / faster' near 1.00 is the same "
        "choice as the faster full step (a few percent is the machine's noise).",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--rows", type=int, default=128, help="learner (= expert) rows per step")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    cpu = cpu_info()
    entry = {
        "cpu": cpu,
        "torch": torch.__version__,
        "rows": [measure_task(task, args.rows, args.repeats) for task in TASKS],
    }
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "precision.json"
    results = json.loads(path.read_text()) if path.is_file() else {}
    results[cpu_key(cpu)] = entry
    path.write_text(json.dumps(results, indent=2) + "\n")
    (args.out / "precision.md").write_text(markdown(results))
    print(markdown(results))
    return results


if __name__ == "__main__":
    main()
