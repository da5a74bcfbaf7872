"""Keane-Wolpin speed and memory: enumeration, exact solve and an exact 63-dim score pass.

`python -m bench.bench_kw [--horizon 50]` (or `make bench`) runs each part in a fresh subprocess
(so its peak RSS is its own) and writes bench/results/kw.json and kw.md. Goal for the full model
(T = 50, 59.3M states): solve < 10 s, score pass < 60 s on 2 cores, < 8 GB.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def _peak_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # Linux: kilobytes


def run_part(part: str, horizon: int) -> dict:
    """Time one part in this process: enumerate | solve | score (float32, nothing but t+1 kept)."""
    import numpy as np

    from gac.envs.kw.params import load_params
    from gac.envs.kw.solve import KWModel, backward_pass
    from gac.envs.kw.states import KWStateSpace

    params = load_params()
    t0 = time.perf_counter()
    space = KWStateSpace(horizon, params.school_start, params.max_school)
    enum_s = time.perf_counter() - t0
    out = {"part": part, "horizon": horizon, "states": space.num_states(), "enumerate_s": enum_s}
    if part != "enumerate":
        model = KWModel(space, params, 2.5, dtype=np.float32, cache_designs=False)
        t0, c0 = time.perf_counter(), time.process_time()
        res = backward_pass(model, params.theta, keep_policy=False, gradient=part == "score")
        out[f"{part}_s"] = time.perf_counter() - t0
        out[f"{part}_cpu_s"] = time.process_time() - c0  # wall time inflates on a shared machine
        out["v0_mean"] = float(res.v0.mean())
        if res.gbar0 is not None:
            out["gbar0_norm"] = float(np.linalg.norm(res.gbar0))
    out["peak_rss_gb"] = _peak_gb()
    return out


def main(horizon: int = 50) -> list[dict]:
    """Run enumerate / solve / score in subprocesses and write the results files."""
    rows = []
    for part in ("enumerate", "solve", "score"):
        proc = subprocess.run(
            [sys.executable, "-m", "bench.bench_kw", "--part", part, "--horizon", str(horizon)],
            capture_output=True,
            text=True,
            check=True,
        )
        rows.append(json.loads(proc.stdout.strip().splitlines()[-1]))
        print(rows[-1])
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "kw.json").write_text(json.dumps(rows, indent=2) + "\n")
    lines = ["| part | T | states | wall s | CPU s | peak RSS (GB) |", "|---|---|---|---|---|---|"]
    for r in rows:
        secs = r.get(f"{r['part']}_s", r["enumerate_s"])
        cpu = r.get(f"{r['part']}_cpu_s", float("nan"))
        lines.append(
            f"| {r['part']} | {r['horizon']} | {r['states']:,} | {secs:.1f} | {cpu:.1f} | "
            f"{r['peak_rss_gb']:.2f} |"
        )
    (RESULTS / "kw.md").write_text("\n".join(lines) + "\n")
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--part", choices=["enumerate", "solve", "score"])
    parser.add_argument("--horizon", type=int, default=50)
    args = parser.parse_args()
    if args.part:
        print(json.dumps(run_part(args.part, args.horizon)))
    else:
        main(args.horizon)
