"""Score-learning cost: per-sample reward Jacobians and Q-gradient updates vs a SAC critic update
(`make bench`, or `python -m bench.bench_score [--batch-size 256] [--repeats 5] [--device cpu]`).

For the GAC reward MLP r_theta (obs+action -> 64 -> 1, sigmoid) on cartpole (obs 5, action 1:
dim theta = 513) and quadruped (obs 78, action 12: dim theta = 5889), with one batch of random
inputs, it times:
  - the per-sample Jacobian grad_theta r(x_b, a_b), `[B, P]`: torch.func (vmap of grad over
    functional_call), the closed form (`gac.score.reward_grad.sequential_per_sample_grad`), and a
    Python loop of torch.autograd.grad calls (the obvious baseline);
  - one Eq. 4 update of g_psi (1024 x 2 MLP -> P outputs; target forward, Adam step, soft target
    update), given the reward Jacobian;
  - one full Eq. 4 step: Jacobian (auto = closed form) + update;
  - GAC's learner + expert Q-gradients: two separate g_psi updates vs one update of a single
    g_psi with a learner/expert indicator input on the concatenated 2B batch;
  - one SAC critic update (`gac.algos.sac.SAC.update_critic`, twin 1024 x 2 Q-networks, same
    batch and observation/action sizes): the cost a Q-gradient update is compared against.
Each timing is the best over `--repeats` blocks (the machine is shared; the best is the least
disturbed) of the mean over a block. Results: bench/results/score.json and bench/results/score.md.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from gac.run.provenance import cpu_info

RESULTS = Path(__file__).resolve().parent / "results"
TASKS = {"cartpole_swingup": (5, 1), "quadruped_run": (78, 12)}  # (obs dim, action dim)
HIDDEN_DIM, HIDDEN_DEPTH = 1024, 2


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def best_ms(fn: Callable[[], Any], device: torch.device, repeats: int, iters: int) -> float:
    """Best over `repeats` blocks of the mean wall time (ms) of `iters` calls, after a warm-up."""
    fn()
    _sync(device)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(iters):
            fn()
        _sync(device)
        best = min(best, (time.perf_counter() - start) / iters * 1e3)
    return best


def loop_jacobian(reward: torch.nn.Module, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    """Baseline: one torch.autograd.grad call per sample, `[B, P]`."""
    params = list(reward.parameters())
    rows = []
    for b in range(obs.shape[0]):
        grads = torch.autograd.grad(reward(obs[b : b + 1], action[b : b + 1]).sum(), params)
        rows.append(torch.cat([g.reshape(-1) for g in grads]))
    return torch.stack(rows)


def measure_task(task: str, batch_size: int, repeats: int, device: torch.device) -> dict[str, Any]:
    from gac.algos.sac import SAC
    from gac.data.batches import TransitionBatch
    from gac.score import RewardMLP, ScoreLearner, num_params, per_sample_reward_grad
    from gac.score.reward_grad import func_per_sample_grad, sequential_per_sample_grad

    obs_dim, action_dim = TASKS[task]
    gen = torch.Generator().manual_seed(0)
    torch.manual_seed(0)
    reward = RewardMLP(obs_dim, action_dim).to(device)
    P = num_params(reward)

    def rand(*shape: int) -> torch.Tensor:
        return torch.randn(*shape, generator=gen).to(device)

    batch = TransitionBatch(
        obs=rand(batch_size, obs_dim),
        action=torch.tanh(rand(batch_size, action_dim)),
        reward=rand(batch_size, 1),
        next_obs=rand(batch_size, obs_dim),
        discount=torch.ones(batch_size, 1, device=device),
        next_action=torch.tanh(rand(batch_size, action_dim)),
    )
    inputs = reward.inputs(batch.obs, batch.action)
    closed = sequential_per_sample_grad(reward.net, inputs)
    func = func_per_sample_grad(reward, batch.obs, batch.action)
    max_diff = float((closed - func).abs().max())

    learner = ScoreLearner(
        obs_dim, action_dim, P, 0.99, HIDDEN_DIM, HIDDEN_DEPTH, use_score_net=False, device=device
    )
    shared = ScoreLearner(
        obs_dim,
        action_dim,
        P,
        0.99,
        HIDDEN_DIM,
        HIDDEN_DEPTH,
        use_score_net=False,
        num_indicators=2,
        device=device,
    )
    both = TransitionBatch(*(torch.cat([v, v]) for v in batch))
    both_grad, ids = (
        torch.cat([closed, closed]),
        torch.arange(2, device=device).repeat_interleave(batch_size),
    )
    sac = SAC(
        (obs_dim,), action_dim, hidden_dim=HIDDEN_DIM, hidden_depth=HIDDEN_DEPTH, device=device
    )

    def q_update() -> None:
        learner.update_q_gradient(batch, batch.next_action, closed)

    def full_step() -> None:
        grad_r = per_sample_reward_grad(reward, batch.obs, batch.action)
        learner.update_q_gradient(batch, batch.next_action, grad_r)

    small = max(2, repeats)
    out: dict[str, Any] = {
        "obs_dim": obs_dim,
        "action_dim": action_dim,
        "dim_theta": P,
        "q_gradient_net_params": num_params(learner.q_gradient_net),
        "sac_critic_params": num_params(sac.critic),
        "closed_vs_func_max_abs_diff": max_diff,
        "jacobian_closed_ms": best_ms(
            lambda: sequential_per_sample_grad(reward.net, inputs), device, repeats, 20
        ),
        "jacobian_func_ms": best_ms(
            lambda: func_per_sample_grad(reward, batch.obs, batch.action), device, repeats, 20
        ),
        "jacobian_loop_ms": best_ms(
            lambda: loop_jacobian(reward, batch.obs, batch.action), device, small, 1
        ),
        "q_gradient_update_ms": best_ms(q_update, device, repeats, 5),
        "q_gradient_full_step_ms": best_ms(full_step, device, repeats, 5),
        "learner_and_expert_two_nets_ms": 2 * best_ms(q_update, device, repeats, 5),
        "learner_and_expert_indicator_ms": best_ms(
            lambda: shared.update_q_gradient(both, both.next_action, both_grad, ids),
            device,
            repeats,
            5,
        ),
        "sac_critic_update_ms": best_ms(lambda: sac.update_critic(batch), device, repeats, 5),
    }
    sac_ms = out["sac_critic_update_ms"]
    out["ratio_q_update_vs_sac_critic"] = out["q_gradient_update_ms"] / sac_ms
    out["ratio_full_step_vs_sac_critic"] = out["q_gradient_full_step_ms"] / sac_ms
    out["ratio_func_vs_closed"] = out["jacobian_func_ms"] / out["jacobian_closed_ms"]
    out["ratio_loop_vs_closed"] = out["jacobian_loop_ms"] / out["jacobian_closed_ms"]
    return out


def run(batch_size: int, repeats: int, device: str, threads: int) -> dict[str, Any]:
    torch.set_num_threads(threads)
    dev = torch.device(device)
    results: dict[str, Any] = {
        "batch_size": batch_size,
        "hidden": [HIDDEN_DIM] * HIDDEN_DEPTH,
        "device": str(dev) if dev.type != "cuda" else torch.cuda.get_device_name(dev),
        "torch_threads": threads,
        "torch_version": torch.__version__,
        "machine": platform.processor() or platform.machine(),
        "cpu": cpu_info(),
        "repeats": repeats,
        "tasks": {task: measure_task(task, batch_size, repeats, dev) for task in TASKS},
    }
    return results


def to_markdown(results: dict[str, Any]) -> str:
    tasks = results["tasks"]
    names = list(tasks)
    lines = [
        f"Score-learning cost on {results['device']} ({results['torch_threads']} torch thread(s), "
        f"torch {results['torch_version']}), batch {results['batch_size']}, g_psi and SAC critic "
        f"{'x'.join(map(str, results['hidden']))}; best of {results['repeats']} blocks.",
        "",
        "| measure | " + " | ".join(f"{n} (P={tasks[n]['dim_theta']})" for n in names) + " |",
        "| --- |" + " ---: |" * len(names),
    ]
    rows = [
        ("jacobian_closed_ms", "per-sample Jacobian, closed form (ms)"),
        ("jacobian_func_ms", "per-sample Jacobian, torch.func vmap(grad) (ms)"),
        ("jacobian_loop_ms", "per-sample Jacobian, autograd loop (ms)"),
        ("q_gradient_update_ms", "Eq. 4 update of g_psi, Jacobian given (ms)"),
        ("q_gradient_full_step_ms", "Eq. 4 step incl. Jacobian (ms)"),
        ("learner_and_expert_two_nets_ms", "learner + expert: two g_psi updates (ms)"),
        ("learner_and_expert_indicator_ms", "learner + expert: one indicator g_psi, 2B (ms)"),
        ("sac_critic_update_ms", "SAC critic update, twin Q (ms)"),
        ("ratio_q_update_vs_sac_critic", "Eq. 4 update / SAC critic update"),
        ("ratio_full_step_vs_sac_critic", "Eq. 4 step incl. Jacobian / SAC critic update"),
        ("ratio_func_vs_closed", "torch.func / closed form"),
        ("ratio_loop_vs_closed", "autograd loop / closed form"),
    ]
    for key, label in rows:
        fmt = "{:.2f}" if key.startswith("ratio") else "{:.3g}"
        lines.append(f"| {label} | " + " | ".join(fmt.format(tasks[n][key]) for n in names) + " |")
    lines.append("")
    lines.append(
        "closed form vs torch.func max |diff|: "
        + ", ".join(f"{n} {tasks[n]['closed_vs_func_max_abs_diff']:.1e}" for n in names)
    )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", default=str(RESULTS), help="folder for score.json and score.md")
    args = parser.parse_args(argv if argv is not None else [])
    results = run(args.batch_size, args.repeats, args.device, args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "score.json").write_text(json.dumps(results, indent=2) + "\n")
    (out / "score.md").write_text(to_markdown(results))
    print(to_markdown(results))


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
