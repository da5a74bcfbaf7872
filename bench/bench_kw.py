"""Keane-Wolpin speed and memory: enumeration, the exact solve, and the exact 63-dim gradient of the
discounted log-likelihood (GAC, Theorem 2) by its two routes.

`python -m bench.bench_kw [--horizon 50] [--dtype float64]` (or `make bench`; several horizons:
`--horizon 10 20`; BLAS and torch threads: `--threads 1 2`, default 1) runs each part in a fresh subprocess (so its peak RSS is its own) and writes
bench/results/kw.json and kw.md. Parts:
  - enumerate: the reachable state space;
  - solve: soft backward induction keeping log pi_k for every period (what the occupancy route
    and the likelihood need);
  - q_gradient: `gac_exact_objective(form="q_gradient")`, one call: the fused backward pass with
    exact Q-gradients (Eq. 7) + the demos' reward-gradient sum + the likelihood;
  - occupancy: `gac_exact_objective(form="occupancy")`, one call: the solve (keeping pi itself,
    the wages and log pi at the demos), one fused forward pass per period (flows, Jacobian
    contraction, push; Eq. 8) + the same demo terms.
Each timed part is called on a model that caches its designs (as the estimators' runs do): the
first call ("cold") also builds every period's covariates; the next `REPEATS` ("warm") are what
each further estimation step costs, and the best of them is reported (the machine is shared: the
other jobs' load moves single calls by +-20%); speed-ups compare warm calls.
The demonstrations (100 agents) walk uniformly over admissible actions from P_0 (valid paths
without an extra solve; the cost does not depend on which paths). CPU and wall seconds, the
process's peak RSS and its RSS when the timed call starts; the two gradients' relative max-abs
difference; ns per state and the linear extrapolation to the full model (59,306,140 states).
Goal for T = 50: the occupancy route (solve included) <= 1.5x the solve, warm wall.
Threads are pinned (`gac.run.threads`): OpenBLAS's default (one thread per core) spins against
other jobs on a shared machine (measured: one T = 35 gradient 172 s against 3.7 s on one thread).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
PARTS = ("enumerate", "solve", "q_gradient", "occupancy")
FULL_STATES = 59_306_140  # T = 50, four types
NUM_DEMOS = 100
REPEATS = 3  # warm calls per part; the best one is reported (the machine is shared and noisy)


def _peak_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # Linux: kilobytes


def _rss_gb() -> float:
    """Current resident set size (Linux /proc)."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e9


def random_demos(model, num_agents: int, seed: int = 0):
    """Agents drawn from P_0 who pick uniformly among admissible actions, as `Demos`."""
    import numpy as np

    from gac.envs.kw.simulate import Demos, initial_distribution

    rng = np.random.default_rng(seed)
    init = initial_distribution(model)
    flat = rng.choice(init.size, size=num_agents, p=init.ravel() / init.sum())
    type_id, s = np.divmod(flat, init.shape[1])
    state = np.zeros((num_agents, model.horizon), dtype=np.int64)
    action = np.zeros_like(state)
    for k, per in enumerate(model.space.periods):
        state[:, k] = s
        ok = per.admissible[s]
        a = (rng.random(ok.shape) * ok).argmax(axis=1)  # uniform over admissible actions
        action[:, k] = a
        s = per.child[s, a]
    return Demos(type_id=type_id, state=state, action=action)


def _timed(fn) -> tuple[object, float, float]:
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def run_part(
    part: str, horizon: int, dtype: str = "float64", threads: int = 1, repeats: int = REPEATS
) -> dict:
    """Time one part in this process (see the module doc): a cold call and `repeats` warm ones
    (the best of them is reported)."""
    import numpy as np

    from gac.run.threads import set_num_threads

    set_num_threads(threads)

    from gac.algos.kw.estimators import KWProblem, gac_exact_objective
    from gac.envs.kw.fast_exp import exp_backend
    from gac.envs.kw.params import load_params, parameter_scale
    from gac.envs.kw.paths import PathRewards
    from gac.envs.kw.solve import KWModel, backward_pass
    from gac.envs.kw.states import KWStateSpace

    params = load_params()
    space, enum_s, enum_cpu = _timed(
        lambda: KWStateSpace(horizon, params.school_start, params.max_school)
    )
    out = {"part": part, "horizon": horizon, "dtype": dtype, "states": space.num_states()}
    out["threads"] = threads
    out.update(enumerate_s=enum_s, enumerate_cpu_s=enum_cpu)
    if part != "enumerate":
        model = KWModel(space, params, 2.5, dtype=np.dtype(dtype).type, cache_designs=True)
        theta = params.theta
        if part == "solve":

            def call(th):
                return backward_pass(model, th, keep_policy=True)

        else:
            demos = random_demos(model, NUM_DEMOS)
            problem = KWProblem(
                model, demos, PathRewards(model, demos), theta, parameter_scale(params.names)
            )
            call = gac_exact_objective(problem, form=part)
        out["rss_before_gb"] = _rss_gb()
        first, wall, cpu = _timed(lambda: call(theta))
        del first  # (the solve's log pi: not held twice)
        out.update({f"{part}_cold_s": wall, f"{part}_cold_cpu_s": cpu})
        warm = []
        for _ in range(repeats):
            res = None  # the previous call's result (a solve's log pi) is not held during the next
            res, wall, cpu = _timed(lambda: call(theta))
            warm.append((wall, cpu))
        wall, cpu = min(warm)  # the best warm call: the least disturbed by other jobs
        out.update({f"{part}_s": wall, f"{part}_cpu_s": cpu, "warm_walls_s": [w for w, _ in warm]})
        out["exp_backend"] = exp_backend()
        if part == "solve":
            out["v0_mean"] = float(res.v0.mean())
        else:
            out["grad"] = [float(g) for g in res.grad]
            out["value"] = res.value
    out["peak_rss_gb"] = _peak_gb()
    return out


def _subprocess_part(part: str, horizon: int, dtype: str, threads: int = 1) -> dict:
    proc = subprocess.run(
        [sys.executable, "-m", "bench.bench_kw", "--part", part, "--horizon", str(horizon),
         "--dtype", dtype, "--threads", str(threads)],
        capture_output=True,
        text=True,
        check=True,
    )  # fmt: skip
    return json.loads(proc.stdout.strip().splitlines()[-1])


def agreement(rows: list[dict]) -> float:
    """Relative max-abs difference of the occupancy gradient from the Q-gradient one."""
    import numpy as np

    g = {r["part"]: np.array(r["grad"]) for r in rows if "grad" in r}
    return float(np.abs(g["occupancy"] - g["q_gradient"]).max() / np.abs(g["q_gradient"]).max())


def summarize(rows: list[dict]) -> dict:
    """Speed-ups of the occupancy route over the Q-gradient pass and the T = 50 extrapolation."""
    by = {r["part"]: r for r in rows}
    q, o = by["q_gradient"], by["occupancy"]
    n = o["states"]
    s = by["solve"]
    return {
        "horizon": o["horizon"],
        "threads": o.get("threads"),
        "states": n,
        "occupancy_over_solve_wall": o["occupancy_s"] / s["solve_s"],
        "speedup_wall": q["q_gradient_s"] / o["occupancy_s"],
        "speedup_cpu": q["q_gradient_cpu_s"] / o["occupancy_cpu_s"],
        "grad_rel_maxabs_diff": agreement(rows),
        "ns_per_state_cpu": {p: by[p][f"{p}_cpu_s"] / n * 1e9 for p in PARTS[1:]},
        "extrapolated_T50_cpu_s": {p: by[p][f"{p}_cpu_s"] / n * FULL_STATES for p in PARTS[1:]},
    }


def _markdown(rows: list[dict], summaries: list[dict]) -> str:
    lines = [
        "| part | T | threads | dtype | states | wall s (warm) | CPU s (warm) | ns/state (CPU, warm) | "
        "CPU s (cold) | peak RSS (GB) | RSS at start (GB) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p = r["part"]
        wall, cpu = r.get(f"{p}_s", r["enumerate_s"]), r.get(f"{p}_cpu_s", r["enumerate_cpu_s"])
        cold = r.get(f"{p}_cold_cpu_s", cpu)
        lines.append(
            f"| {p} | {r['horizon']} | {r.get('threads', '-')} | {r['dtype']} | {r['states']:,} "
            f"| {wall:.2f} | {cpu:.2f} | "
            f"{cpu / r['states'] * 1e9:.0f} | {cold:.2f} | {r['peak_rss_gb']:.2f} | "
            f"{r.get('rss_before_gb', float('nan')):.2f} |"
        )
    lines += [
        "",
        "| T | threads | occupancy / solve (wall) | occupancy speed-up vs Q-gradient (wall / CPU) "
        "| gradient rel. max-abs diff | T = 50 linear extrapolation, CPU s: solve / q_gradient / "
        "occupancy |",
        "|---|---|---|---|---|---|",
    ]
    for s in summaries:
        ex = s["extrapolated_T50_cpu_s"]
        lines.append(
            f"| {s['horizon']} | {s.get('threads', '-')} | {s['occupancy_over_solve_wall']:.2f}x "
            f"| {s['speedup_wall']:.1f}x / {s['speedup_cpu']:.1f}x | "
            f"{s['grad_rel_maxabs_diff']:.1e} | {ex['solve']:.1f} / {ex['q_gradient']:.1f} / "
            f"{ex['occupancy']:.1f} |"
        )
    lines += [
        "",
        f"q_gradient / occupancy: one call of `gac_exact_objective(form=...)` (value and 63-dim "
        f"gradient of the discounted log-likelihood, {NUM_DEMOS} demos); warm: the best of "
        f"{REPEATS} calls on a model with cached designs (an estimation step), cold: the first (it "
        "also builds the designs); each part in its own process. Extrapolation = CPU ns/state x 59,306,140: at small T the "
        "per-period Python overhead dominates (T = 10 overstates the occupancy route), while the "
        "Q-gradient pass's ns/state grows with the period size (its (S_k, 63) arrays leave the "
        "cache), so the largest measured T is the better predictor and its speed-up probably a lower bound.",
    ]
    backends = sorted({r["exp_backend"] for r in rows if "exp_backend" in r})
    if backends:
        lines.append(f"\nExponentials by {', '.join(backends)} (`gac.envs.kw.fast_exp`).")
    return "\n".join(lines) + "\n"


def main(
    horizon: int | list[int] = 50, dtype: str = "float64", threads: list[int] | None = None
) -> list[dict]:
    """Run every part at each horizon (and thread count) in subprocesses; write the results."""
    horizons = [horizon] if isinstance(horizon, int) else list(horizon)
    rows, summaries = [], []
    for t in horizons:
        for n in threads or [1]:
            part_rows = [_subprocess_part(p, t, dtype, n) for p in PARTS]
            summaries.append(summarize(part_rows))
            for r in part_rows:
                r.pop("grad", None)
                print(r)
            print(summaries[-1])
            rows += part_rows
    from gac.run import provenance  # here: the parts' processes measure their own memory

    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "kw.json").write_text(
        json.dumps({"cpu": provenance.cpu_info(), "parts": rows, "summary": summaries}, indent=2)
        + "\n"
    )
    (RESULTS / "kw.md").write_text(_markdown(rows, summaries))
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--part", choices=PARTS)
    parser.add_argument("--horizon", type=int, nargs="+", default=[50])
    parser.add_argument("--dtype", choices=["float64", "float32"], default="float64")
    parser.add_argument("--threads", type=int, nargs="+", default=[1])
    args = parser.parse_args()
    if args.part:
        print(json.dumps(run_part(args.part, args.horizon[0], args.dtype, args.threads[0])))
    else:
        main(args.horizon, args.dtype, args.threads)
