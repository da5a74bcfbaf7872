"""Wall time of one seed sweep under Hydra's basic (sequential) launcher and the parallel
(joblib) launcher, in the same run: `python -m bench.bench_launchers` (results in
bench/results/launchers.{json,md}).

The sweep is `gac-train -m seed=0,1,2,3` on the gridworld (exact MaxEnt IRL, 300 steps per
job, one torch thread per job); the ratio is what a user gains on this machine's cores.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
SWEEP = ["-m", "seed=0,1,2,3", "num_steps=300", "progress=false", "num_threads=1"]
LAUNCHERS = {"basic (sequential)": [], "parallel (joblib, 2 jobs)": ["hydra/launcher=parallel"]}


def time_sweep(extra: list[str]) -> float:
    """Seconds of wall time for the sweep with `extra` overrides."""
    gac_train = Path(sys.executable).parent / "gac-train"
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run(
            [str(gac_train), *SWEEP, *extra, f"hydra.sweep.dir={tmp}/sweep"],
            cwd=REPO,
            check=True,
            capture_output=True,
            timeout=1800,
        )
        return time.perf_counter() - start


def main() -> None:
    rows = {name: time_sweep(extra) for name, extra in LAUNCHERS.items()}
    base = rows["basic (sequential)"]
    result = {
        "sweep": "gac-train " + " ".join(SWEEP),
        "cores": os.cpu_count(),
        "wall_seconds": rows,
        "speedup_vs_basic": {k: base / v for k, v in rows.items()},
    }
    out = HERE / "results"
    out.mkdir(exist_ok=True)
    (out / "launchers.json").write_text(json.dumps(result, indent=2) + "\n")
    lines = [
        f"Sweep: `{result['sweep']}` on {result['cores']} cores, launchers timed in one run.",
        "",
        "| launcher | wall s | speed-up vs basic |",
        "|---|---|---|",
        *(f"| {k} | {v:.1f} | {base / v:.2f}x |" for k, v in rows.items()),
    ]
    (out / "launchers.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
