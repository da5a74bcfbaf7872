"""The report's figures: learning curves and diagnostic traces (GCL's effective sample size) with
bootstrap bands, final value against the number of demonstrations (Figure 2), performance
profiles; PNGs on matplotlib's Agg backend."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gac.report import stats as report_stats
from gac.report.stats import BOOTSTRAP_REPS, BOOTSTRAP_SEED, CI_LEVEL

Curve = tuple[np.ndarray, np.ndarray]  # (steps, values) of one run


def mean_ci_over_covering_runs(
    runs: list[Curve],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Grid (union of steps), and at each step the mean over the runs that reached it with its
    bootstrap interval (resampling those runs; a point without spread with one run)."""
    grid = np.unique(np.concatenate([s for s, _ in runs]))
    ys = np.stack([np.interp(grid, s, v, left=np.nan, right=np.nan) for s, v in runs])
    bands = [
        report_stats.mean_ci(col[~np.isnan(col)], BOOTSTRAP_REPS, 1 - CI_LEVEL, BOOTSTRAP_SEED)
        for col in ys.T
    ]
    mean, lo, hi = np.array(bands).T
    return grid, mean, lo, hi


def _pyplot():
    """matplotlib's pyplot on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, ax, title: str, path: Path) -> Path:
    """Title, legend and layout of a report figure, written to `path` (PNG, 120 dpi), closed.

    The legend goes below the axes (outside them, so no curve is hidden by it), the figure
    growing with the number of entries."""
    ax.set_title(title, fontsize=9)
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.set_figheight(fig.get_figheight() + 0.18 * len(labels))
        fig.legend(handles, labels, fontsize=7, loc="lower center", frameon=False)
        fig.tight_layout(rect=(0, 0.18 * len(labels) / fig.get_figheight(), 1, 1))
    else:
        fig.tight_layout()
    fig.savefig(path, dpi=120)
    _pyplot().close(fig)
    return path


def _mean_band_figure(
    cells: list[tuple[str, list[Curve]]], ylabel: str, title: str, path: Path, log: bool = False
) -> Path:
    """One figure, a line per (label, runs): the mean over the runs that reached each step with
    its 95% bootstrap band, labelled with the number of runs; `log`: a log-scaled y axis."""
    fig, ax = _pyplot().subplots(figsize=(5, 3.5))
    for label, runs in cells:
        grid, mean, lo, hi = mean_ci_over_covering_runs(runs)
        ax.plot(grid, mean, label=f"{label} (n={len(runs)})")
        ax.fill_between(grid, lo, hi, alpha=0.2)
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("step")
    ax.set_ylabel(f"{ylabel} (mean over runs)")
    return _save(fig, ax, title, path)


def plot_curves(
    curves: dict, metric_names: dict[str, str], out_dir: Path, prefix: str = ""
) -> list[Path]:
    """One PNG per environment: the mean over runs of its metric (`metric_names[env]`) against
    steps with a 95% bootstrap interval of that mean as band, each curve labelled with its
    number of runs."""
    paths = []
    for env in sorted({e for e, _ in curves}):
        cells = [(algo, runs) for (e, algo), runs in sorted(curves.items()) if e == env]
        title = f"{env}: band = {CI_LEVEL:.0%} bootstrap CI of the mean"
        path = out_dir / f"{prefix}curves_{env}.png"
        paths.append(_mean_band_figure(cells, metric_names.get(env, "metric"), title, path))
    return paths


def plot_diagnostics(
    curves: dict[tuple[str, str, str], list[Curve]], out_dir: Path, prefix: str = ""
) -> list[Path]:
    """One PNG per (diagnostic trace, env), e.g. GCL's effective sample size against the step, a
    line per column: the mean over its runs with a 95% bootstrap band, on a log scale when the
    trace is positive (an ESS that collapses from 100 to 1 reads there)."""
    paths = []
    for trace, env in sorted({(t, e) for t, e, _ in curves}):
        cells = [(a, runs) for (t, e, a), runs in sorted(curves.items()) if (t, e) == (trace, env)]
        positive = all(np.all(v > 0) for _, runs in cells for _, v in runs)
        title = f"{env}: {trace} (band: {CI_LEVEL:.0%} bootstrap CI)"
        path = out_dir / f"{prefix}diagnostics_{trace.replace('/', '_')}_{env}.png"
        paths.append(_mean_band_figure(cells, trace, title, path, log=positive))
    return paths


def plot_demos(
    by_demos: dict,
    expert: dict[str, list[float]],
    metric_names: dict[str, str],
    out_dir: Path,
    prefix: str = "",
) -> list[Path]:
    """One PNG per environment (Figure 2): the final value against the number of
    demonstrations, a line per algorithm with the mean and +- one std over its runs as error
    bars, and the expert's return as a dashed line."""
    plt = _pyplot()
    paths = []
    for env in sorted({e for e, _ in by_demos}):
        fig, ax = plt.subplots(figsize=(5, 3.5))
        for (e, algo), values in sorted(by_demos.items()):
            if e != env:
                continue
            ks = sorted(values)
            means = [float(np.mean(values[k])) for k in ks]
            stds = [float(np.std(values[k])) for k in ks]
            n = min(len(values[k]) for k in ks)
            ax.errorbar(ks, means, yerr=stds, marker="o", capsize=3, label=f"{algo} (n>={n})")
        if expert.get(env):
            ax.axhline(float(np.mean(expert[env])), color="k", ls="--", lw=1, label="expert")
        ax.set_xlabel("number of demonstrations")
        ax.set_ylabel(f"final {metric_names.get(env, 'metric')}")
        path = out_dir / f"{prefix}demos_{env}.png"
        paths.append(_save(fig, ax, f"{env}: mean +- std over runs", path))
    return paths


def plot_reward_along_runs(
    along: dict[tuple[str, str], dict[int, list[dict[str, Any]]]], out_dir: Path, prefix: str = ""
) -> list[Path]:
    """One PNG per env: per source run (`gac.report.tables.reward_along_runs`), against the
    snapshot's step, the re-optimised return (mean +- std over its runs) and the source's own
    evaluation at that step (dashed)."""
    plt = _pyplot()
    paths = []
    for env in sorted({e for e, _ in along}):
        fig, ax = plt.subplots(figsize=(5, 3.5))
        for index, ((e, source), steps) in enumerate(sorted(along.items())):
            if e != env:
                continue
            name = Path(source).name
            xs = sorted(steps)
            returns = [[float(x["return"]) for x in steps[s]] for s in xs]
            means, stds = [float(np.mean(r)) for r in returns], [float(np.std(r)) for r in returns]
            color = f"C{index % 10}"
            ax.errorbar(xs, means, yerr=stds, marker="o", capsize=3, color=color,
                        label=f"{name}: re-optimised")  # fmt: skip
            then = [(s, steps[s][0]["source_return"]) for s in xs]
            then = [(s, float(v)) for s, v in then if v is not None]
            if then:
                ax.plot(*zip(*then, strict=True), ls="--", marker=".", color=color,
                        label=f"{name}: source then")  # fmt: skip
        ax.set_xlabel("source step of the reward snapshot")
        ax.set_ylabel("true return")
        path = out_dir / f"{prefix}reward_along_run_{env}.png"
        paths.append(_save(fig, ax, f"{env}: each snapshot re-optimised (mean +- std)", path))
    return paths


def plot_profiles(profiles: dict[str, Any], out_dir: Path, prefix: str = "") -> Path | None:
    """`profiles.png`: one line per algo, the fraction of its runs with a normalised score
    above tau, with its stratified-bootstrap band (None without profiles)."""
    if not profiles["algos"]:
        return None
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for algo, profile in profiles["algos"].items():
        ax.plot(profiles["taus"], profile["fraction"], label=algo)
        ax.fill_between(profiles["taus"], profile["lo"], profile["hi"], alpha=0.2)
    ax.set_xlabel("normalised score tau (final value / expert return)")
    ax.set_ylabel("fraction of runs with score > tau")
    title = f"Performance profiles (band: {CI_LEVEL:.0%} stratified bootstrap CI)"
    return _save(fig, ax, title, out_dir / f"{prefix}profiles.png")
