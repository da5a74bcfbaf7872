"""`gac-report <sweep dir>`: a Markdown table of mean ± std over seeds, plus learning-curve PNGs.

Every run directory under the sweep (any depth) that holds `config.yaml` and `metrics.json` counts.
Rows are environments, columns algorithms (GAC runs are labelled with their score learner), cells
`mean ± std (n)` of the final metric over seeds: the layout of the paper's Tables 1-3. The metric
defaults to `eval/reward_mse` for identification runs (tabular and KW families) and
`eval/episode_reward` for RL runs. Imitation runs (a `demos` file in their config) add an
`expert (demos)` column: the true return of the demonstrations they learned from, as the
paper's Table 2 reports the expert beside the algorithms.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from gac.checkpoint import atomic_write_text
from gac.data.demos import DemonstrationsError, load_demonstrations
from gac.logging import read_metrics

EXPERT_LABEL = "expert (demos)"

DEFAULT_METRIC = {
    "tabular": "eval/reward_mse",
    "kw": "eval/reward_mse",
    "dmc": "eval/episode_reward",
}


def find_runs(sweep_dir: Path) -> list[Path]:
    """Run directories under `sweep_dir` (those with config.yaml and metrics.json)."""
    return sorted(
        p.parent for p in sweep_dir.rglob("metrics.json") if (p.parent / "config.yaml").exists()
    )


def column_label(cfg) -> str:
    """Column name: the algo, GAC with its score learner (and its non-default reward states)."""
    algo = cfg.algo.name
    if algo == "gac" and cfg.get("score") is not None:
        states = OmegaConf.select(cfg, "algo.dmc.reward_states", default="initial")
        extra = "" if states in (None, "initial") else f", Eq. 7 at {states}"
        return f"gac ({cfg.score.name}{extra})"
    return algo


def demonstration_returns(cfg) -> list[float]:
    """True returns of the demonstrations an imitation run used ([] if none or unreadable)."""
    if cfg.get("demos") is None or cfg.env.get("family") != "dmc":
        return []
    try:
        demos = load_demonstrations(cfg.demos, num_episodes=cfg.get("num_demos"))
    except DemonstrationsError:
        return []
    return [float(r) for r in demos.episode_returns]


def collect(runs: list[Path], metric: str | None) -> tuple[dict, dict, dict[str, str]]:
    """Final values and curves keyed by (env, algo label): lists over seeds; and the metric
    reported for each env (`metric`, else its family's default).

    Also the demonstrations' returns under (env, EXPERT_LABEL), each distinct demos file and
    count once, when the metric is the default episode return.
    """
    metric_names: dict[str, str] = {}
    finals: dict[tuple[str, str], list[float]] = defaultdict(list)
    curves: dict[tuple[str, str], list[tuple[np.ndarray, np.ndarray]]] = defaultdict(list)
    seen_demos: set[tuple[str, str, str]] = set()
    for run in runs:
        cfg = OmegaConf.load(run / "config.yaml")
        demos_key = (cfg.env.name, str(cfg.get("demos")), str(cfg.get("num_demos")))
        if metric in (None, "eval/episode_reward") and demos_key not in seen_demos:
            seen_demos.add(demos_key)
            if returns := demonstration_returns(cfg):
                finals[(cfg.env.name, EXPERT_LABEL)].extend(returns)
        key_metric = metric or DEFAULT_METRIC.get(cfg.env.get("family"), "eval/reward_mse")
        metric_names[cfg.env.name] = key_metric
        final = json.loads((run / "metrics.json").read_text())
        if final.get(key_metric) is None:
            continue
        key = (cfg.env.name, column_label(cfg))
        finals[key].append(float(final[key_metric]))
        points = [
            (r["step"], r[key_metric])
            for r in read_metrics(run / "metrics.jsonl")
            if r.get(key_metric) is not None
        ]
        if len(points) > 1:
            steps, values = np.array(points, dtype=float).T
            curves[key].append((steps, values))
    return finals, curves, metric_names


def markdown_table(finals: dict[tuple[str, str], list[float]], metric_name: str) -> str:
    envs = sorted({e for e, _ in finals})
    algos = sorted({a for _, a in finals})
    lines = [f"| {metric_name} | " + " | ".join(algos) + " |", "|---" * (len(algos) + 1) + "|"]
    for env in envs:
        cells = []
        for algo in algos:
            vals = finals.get((env, algo))
            if not vals:
                cells.append("-")
                continue
            std = np.std(vals, ddof=1) if len(vals) > 1 else 0.0
            cells.append(f"{np.mean(vals):.4g} ± {std:.2g} ({len(vals)})")
        lines.append(f"| {env} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_curves(curves: dict, metric_names: dict[str, str], out_dir: Path) -> list[Path]:
    """One PNG per environment: mean ± std over seeds of its metric (`metric_names[env]`)
    against steps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for env in sorted({e for e, _ in curves}):
        fig, ax = plt.subplots(figsize=(5, 3.5))
        for (e, algo), runs in sorted(curves.items()):
            if e != env:
                continue
            grid = np.unique(np.concatenate([s for s, _ in runs]))
            ys = np.stack([np.interp(grid, s, v) for s, v in runs])
            mean, std = ys.mean(0), ys.std(0)
            ax.plot(grid, mean, label=f"{algo} (n={len(runs)})")
            ax.fill_between(grid, mean - std, mean + std, alpha=0.2)
        ax.set_xlabel("step")
        ax.set_ylabel(metric_names.get(env, "metric"))
        ax.set_title(env)
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = out_dir / f"curves_{env}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths


def write_report(sweep_dir: Path, out: Path | None = None, metric: str | None = None) -> Path:
    """Write `<sweep>/report.md` (or `out`) and curve PNGs beside it; returns the Markdown path."""
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise SystemExit(f"not a directory: {sweep_dir}")
    runs = find_runs(sweep_dir)
    if not runs:
        raise SystemExit(f"no runs (config.yaml + metrics.json) under {sweep_dir}")
    finals, curves, metric_names = collect(runs, metric)
    name = metric or "final metric (mean ± std (seeds))"
    text = f"# Report for {sweep_dir}\n\n{len(runs)} runs.\n\n" + markdown_table(finals, name)
    out = out or sweep_dir / "report.md"
    pngs = plot_curves(curves, metric_names, out.parent) if curves else []
    if pngs:
        text += "\n" + "\n".join(f"![{p.stem}]({p.name})" for p in pngs) + "\n"
    atomic_write_text(out, text)
    return out
