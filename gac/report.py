"""`gac-report <sweep dir>`: a Markdown table of mean ± std over seeds, a JSON twin, curve PNGs.

A run directory is any folder under the sweep (any depth) holding `config.yaml` directly, except
Hydra's `.hydra/` folders and anything inside a `wandb/` folder (the wandb logger keeps its own
`config.yaml` there). Each run has a status:

- `finished`: `metrics.json` with `"status": "finished"`, or without a `status` key (older runs);
- `diverged`: `metrics.json` with `"status": "diverged"`, `diverged_step`, `diverged_quantity`;
- `incomplete`: no (readable) `metrics.json`: killed, still running or crashed.

Rows are environments, columns algorithms (GAC runs are labelled with their score learner), cells
`mean ± std (n=N)` of the final metric over the N finished runs that report it: the layout of the
paper's Tables 1-3. Runs left out are counted in the cell, e.g. `835.1 ± 12 (n=3; 1 diverged,
1 incomplete, 1 missing metric)`, and listed below the table; a cell without such a run is
`- (n=0; ...)`. The metric defaults to `eval/reward_mse` for identification runs (tabular and KW
families) and `eval/episode_reward` for RL runs; a `metric=` that no run reports is a
`ValueError` naming the available keys, raised before anything is written. Imitation runs
(a `demos` file in their config) add an `expert (demos)` column: the true return of the
demonstrations they learned from, as the paper's Table 2 reports the expert beside the algorithms.

Beside `report.md` (or `out`) goes `report.json` (`<out stem>.json`):
`{"sweep", "protocol": {shared settings, seeds, num_steps and eval cadence per env}, "metric":
{env: key}, "results": {env: {algo: [final value per counted run]}}, "results_last3": {the same
runs' means of their last three evaluations, null with fewer},
"runs": {env: {algo: {"finished", "diverged", "incomplete", "missing_metric"}}}, "excluded":
[{"run", "env", "algo", "status", ...}], "expert": {env: mean demo return}}` (`expert` only when
there is one). The four counts partition a cell's runs: `finished` counts the finished runs with
the metric (the `n` of the statistics, `len` of the results list), `missing_metric` the finished
runs without it. Values are in the sorted order of the run directories. Curves (one PNG per env)
are drawn from finished and incomplete runs, each run over the steps it reached.
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from gac.checkpoint import atomic_write_text
from gac.data.demos import DemonstrationsError, load_demonstrations
from gac.errors import UserError
from gac.logging import METRICS_FINAL, METRICS_JSONL, read_metrics

EXPERT_LABEL = "expert (demos)"

DEFAULT_METRIC = {
    "tabular": "eval/reward_mse",
    "kw": "eval/reward_mse",
    "dmc": "eval/episode_reward",
}

FINISHED, DIVERGED, INCOMPLETE, MISSING_METRIC = (
    "finished",
    "diverged",
    "incomplete",
    "missing_metric",
)
COUNT_KEYS = (FINISHED, DIVERGED, INCOMPLETE, MISSING_METRIC)
_COUNT_WORDS = {DIVERGED: "diverged", INCOMPLETE: "incomplete", MISSING_METRIC: "missing metric"}
_BOOKKEEPING_KEYS = {"step", "status", "diverged_step", "diverged_quantity"}
_SKIPPED_DIRS = {".hydra", "wandb"}


@dataclass(frozen=True)
class Run:
    """One run directory: its config, status, final metrics (`{}` if incomplete) and records."""

    path: Path
    cfg: DictConfig
    status: str
    final: dict[str, Any]
    records: list[dict[str, Any]]

    @property
    def env(self) -> str:
        return str(self.cfg.env.name)

    @property
    def label(self) -> str:
        return column_label(self.cfg)


@dataclass
class Cell:
    """One (env, algo) cell: final values of the counted runs and the counts by status."""

    values: list[float] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(COUNT_KEYS, 0))

    def add(self, kind: str, value: float | None = None) -> None:
        self.counts[kind] += 1
        if value is not None:
            self.values.append(value)


Curve = tuple[np.ndarray, np.ndarray]


@dataclass
class Summary:
    """Everything the report shows, gathered from the runs."""

    cells: dict[tuple[str, str], Cell] = field(default_factory=lambda: defaultdict(Cell))
    expert: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    curves: dict[tuple[str, str], list[Curve]] = field(default_factory=lambda: defaultdict(list))
    metric_names: dict[str, str] = field(default_factory=dict)
    excluded: list[dict[str, Any]] = field(default_factory=list)
    last3: dict[tuple[str, str], list[float]] = field(default_factory=lambda: defaultdict(list))
    protocol: dict[str, Any] = field(default_factory=dict)


# Settings a results file records as its protocol (values shared by all runs, else the list of
# distinct values); `protocol` is an experiment config's own section (experiment=table2_cpu).
PROTOCOL_KEYS = (
    "protocol",
    "rl.name",
    "num_demos",
    "rl.num_eval_episodes",
    "rl.num_final_eval_episodes",
    "rl.seed_steps",
    "rl.batch_size",
    "rl.hidden_dim",
    "rl.gac",
)


def protocol_of(runs: list[Run]) -> dict[str, Any]:
    """The settings behind a report: `PROTOCOL_KEYS` (shared value, or distinct values),
    the seeds, and the budget and evaluation cadence per env."""
    values: dict[str, list[Any]] = defaultdict(list)
    for run in runs:
        for key in PROTOCOL_KEYS:
            value = OmegaConf.select(run.cfg, key, default=None)
            if isinstance(value, DictConfig):
                value = OmegaConf.to_container(value, resolve=True)
            if value is not None and value not in values[key]:
                values[key].append(value)
    doc: dict[str, Any] = {k: v[0] if len(v) == 1 else v for k, v in values.items()}
    doc["seeds"] = sorted({int(run.cfg.get("seed", 0)) for run in runs})
    doc["num_steps"] = {run.env: OmegaConf.select(run.cfg, "num_steps") for run in runs}
    doc["eval_every_steps"] = {
        run.env: OmegaConf.select(run.cfg, "rl.eval_every_steps", default=None) for run in runs
    }
    return doc


def last_evaluations_mean(run: Run, key: str, count: int = 3) -> float | None:
    """Mean of the run's last `count` logged values of `key` (None if it has fewer)."""
    values = [r[key] for r in run.records if r.get(key) is not None]
    return float(np.mean(values[-count:])) if len(values) >= count else None


def find_runs(sweep_dir: Path) -> list[Path]:
    """Run directories under `sweep_dir`: folders holding `config.yaml`, sorted (not `.hydra/`,
    nothing inside `wandb/`)."""
    sweep_dir = Path(sweep_dir)
    runs = []
    for cfg_path in sweep_dir.rglob("config.yaml"):
        parts = cfg_path.parent.relative_to(sweep_dir).parts
        if not _SKIPPED_DIRS.intersection(parts):
            runs.append(cfg_path.parent)
    return sorted(runs)


def _read_final(run_dir: Path) -> dict[str, Any] | None:
    """The run's `metrics.json`, or None when absent or unreadable (a run still being written)."""
    try:
        final = json.loads((run_dir / METRICS_FINAL).read_text(encoding="utf-8"))
    except (FileNotFoundError, json.JSONDecodeError):
        return None
    return final if isinstance(final, dict) else None


def run_status(final: dict[str, Any] | None) -> str:
    """`incomplete` without metrics.json, else its `status` (`finished` when it has none)."""
    if final is None:
        return INCOMPLETE
    return str(final.get("status", FINISHED))


def load_run(run_dir: Path) -> Run:
    """Read a run directory's config, status, final metrics and metric records."""
    final = _read_final(run_dir)
    return Run(
        path=run_dir,
        cfg=OmegaConf.load(run_dir / "config.yaml"),
        status=run_status(final),
        final=final or {},
        records=read_metrics(run_dir / METRICS_JSONL),
    )


def transfer_source_algo(cfg) -> str | None:
    """The algorithm of a transfer run's source run (None if unreadable or not a transfer)."""
    source = OmegaConf.select(cfg, "algo.source", default=None)
    path = Path(str(source)) / "config.yaml" if source else None
    if path is None or not path.is_file():
        return None
    return str(OmegaConf.load(path).algo.name)


def column_label(cfg) -> str:
    """Column name: the algo, GAC with its score learner (and its non-default reward states);
    a transfer run (Table 3) by the algorithm whose reward it re-optimised, `<algo> reward`."""
    algo = cfg.algo.name
    if algo == "transfer":
        return f"{transfer_source_algo(cfg) or 'transfer'} reward"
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


def metric_keys(runs: list[Run]) -> list[str]:
    """Sorted metric keys reported by the finished runs' metrics.json or any run's records."""
    keys: set[str] = set()
    for run in runs:
        if run.status == FINISHED:
            keys.update(run.final)
        for record in run.records:
            keys.update(record)
    return sorted(keys - _BOOKKEEPING_KEYS)


def check_metric(runs: list[Run], metric: str | None) -> None:
    """Raise ValueError, listing the available keys, if `metric` is given and no run has it."""
    if metric is None:
        return
    available = metric_keys(runs)
    if metric not in available:
        listed = ", ".join(available) or "none"
        raise ValueError(f"no run reports metric {metric!r}; available metrics: {listed}")


def run_metric(run: Run, metric: str | None) -> str:
    """The metric reported for this run: `metric`, else its env family's default."""
    return metric or DEFAULT_METRIC.get(run.cfg.env.get("family"), "eval/reward_mse")


def run_curve(run: Run, key: str) -> Curve | None:
    """(steps, values) of `key` in the run's records, or None with fewer than two points."""
    points = [(r["step"], r[key]) for r in run.records if r.get(key) is not None]
    if len(points) < 2:
        return None
    steps, values = np.array(points, dtype=float).T
    return steps, values


def exclusion(run: Run, sweep_dir: Path, key: str) -> dict[str, Any]:
    """The `excluded` entry of a run left out of the statistics."""
    entry: dict[str, Any] = {
        "run": run.path.relative_to(sweep_dir).as_posix(),
        "env": run.env,
        "algo": run.label,
        "status": run.status,
    }
    if run.status == DIVERGED:
        entry["diverged_step"] = run.final.get("diverged_step")
        entry["diverged_quantity"] = run.final.get("diverged_quantity")
    elif run.status == FINISHED:
        entry["missing_metric"] = key
    return entry


def _add_expert(summary: Summary, run: Run, metric: str | None, seen: set[tuple]) -> None:
    """Add the demonstrations' returns of an imitation run, once per demos file and count."""
    demos_key = (run.env, str(run.cfg.get("demos")), str(run.cfg.get("num_demos")))
    if metric in (None, "eval/episode_reward") and demos_key not in seen:
        seen.add(demos_key)
        summary.expert[run.env].extend(demonstration_returns(run.cfg))


def _add_run(summary: Summary, run: Run, key: str, sweep_dir: Path) -> None:
    """Count the run in its cell, add its final value (if counted) and curve."""
    cell = summary.cells[(run.env, run.label)]
    value = run.final.get(key) if run.status == FINISHED else None
    if value is not None:
        cell.add(FINISHED, float(value))
        summary.last3[(run.env, run.label)].append(last_evaluations_mean(run, key))
    else:
        kind = MISSING_METRIC if run.status == FINISHED else run.status
        cell.add(kind if kind in COUNT_KEYS else INCOMPLETE)
        summary.excluded.append(exclusion(run, sweep_dir, key))
    if run.status in (FINISHED, INCOMPLETE) and (curve := run_curve(run, key)) is not None:
        summary.curves[(run.env, run.label)].append(curve)


def collect(runs: list[Run], metric: str | None, sweep_dir: Path) -> Summary:
    """Gather cells, expert returns, curves, metric names and exclusions from `runs`."""
    summary = Summary()
    seen_demos: set[tuple] = set()
    for run in runs:
        _add_expert(summary, run, metric, seen_demos)
        key = run_metric(run, metric)
        summary.metric_names[run.env] = key
        _add_run(summary, run, key, sweep_dir)
    summary.expert = {env: r for env, r in summary.expert.items() if r}
    summary.protocol = protocol_of(runs)
    return summary


def format_stats(values: list[float], notes: str = "") -> str:
    """`mean ± std (n=N)` (sample std; 0 for one value), `- (n=0)` without values; `notes`
    are appended after `; `."""
    n = f"n={len(values)}" + (f"; {notes}" if notes else "")
    if not values:
        return f"- ({n})"
    std = np.std(values, ddof=1) if len(values) > 1 else 0.0
    return f"{np.mean(values):.4g} ± {std:.2g} ({n})"


def format_cell(cell: Cell | None) -> str:
    """A table cell: the statistics and how many runs were left out, by reason."""
    if cell is None:
        return "-"
    notes = ", ".join(f"{cell.counts[k]} {w}" for k, w in _COUNT_WORDS.items() if cell.counts[k])
    return format_stats(cell.values, notes)


def markdown_table(summary: Summary, metric_name: str) -> str:
    """The table: a row per env, a column per algo (and the expert column when present)."""
    envs = sorted({e for e, _ in summary.cells} | set(summary.expert))
    algos = sorted({a for _, a in summary.cells})
    columns = algos + ([EXPERT_LABEL] if summary.expert else [])
    lines = [f"| {metric_name} | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
    for env in envs:
        cells = [format_cell(summary.cells.get((env, algo))) for algo in algos]
        if summary.expert:
            expert = summary.expert.get(env)
            cells.append(format_stats(expert) if expert else "-")
        lines.append(f"| {env} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def last3_markdown(summary: Summary) -> str:
    """A table of the mean over counted runs of each run's last-three-evaluations mean."""
    envs = sorted({env for env, _ in summary.last3})
    algos = sorted({algo for _, algo in summary.last3})
    if not envs:
        return ""
    lines = [
        "Mean of the last three evaluations (mean ± std over the same runs):",
        "",
        "| | " + " | ".join(algos) + " |",
        "|---" * (len(algos) + 1) + "|",
    ]
    for env in envs:
        cells = []
        for algo in algos:
            values = [v for v in summary.last3.get((env, algo), []) if v is not None]
            cells.append(format_stats(values) if values else "-")
        lines.append(f"| {env} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def describe_exclusion(entry: dict[str, Any]) -> str:
    """One Markdown list item for an excluded run."""
    if entry["status"] == DIVERGED:
        why = f"diverged at step {entry['diverged_step']} ({entry['diverged_quantity']})"
    elif entry["status"] == FINISHED:
        why = f"finished without {entry['missing_metric']}"
    else:
        why = entry["status"]
    return f"- `{entry['run']}` ({entry['env']}, {entry['algo']}): {why}"


def exclusions_markdown(summary: Summary) -> str:
    """The note under the table and the list of runs left out of the statistics."""
    text = (
        "Statistics are over finished runs only (those reporting the metric): diverged, "
        "incomplete (no metrics.json: killed, running or crashed) and finished runs without "
        "the metric are counted in the cell but excluded.\n"
    )
    if summary.excluded:
        text += "\nExcluded runs:\n\n" + "\n".join(map(describe_exclusion, summary.excluded)) + "\n"
    return text


def runs_line(summary: Summary) -> str:
    """`N runs: a finished (b without the metric), c diverged, d incomplete.` (non-zero parts)."""
    totals = dict.fromkeys(COUNT_KEYS, 0)
    for cell in summary.cells.values():
        for k, v in cell.counts.items():
            totals[k] += v
    missing = totals.pop(MISSING_METRIC)
    totals[FINISHED] += missing
    parts = [f"{v} {k}" for k, v in totals.items() if v]
    if missing:
        parts[0] += f" ({missing} without the metric)"
    return f"{sum(totals.values())} runs: {', '.join(parts)}."


def report_json(summary: Summary, sweep_dir: Path) -> dict[str, Any]:
    """The JSON twin of the table (see the module docstring for its shape)."""
    results: dict[str, dict[str, list[float]]] = defaultdict(dict)
    runs: dict[str, dict[str, dict[str, int]]] = defaultdict(dict)
    for (env, algo), cell in sorted(summary.cells.items()):
        results[env][algo] = cell.values
        runs[env][algo] = cell.counts
    doc: dict[str, Any] = {
        "sweep": str(sweep_dir),
        "protocol": summary.protocol,
        "metric": dict(sorted(summary.metric_names.items())),
        "results": dict(results),
        "results_last3": {  # per counted run: the mean of its last three evaluations
            env: {algo: summary.last3.get((env, algo), []) for algo in algos}
            for env, algos in results.items()
        },
        "runs": dict(runs),
        "excluded": summary.excluded,
    }
    if summary.expert:
        doc["expert"] = {env: float(np.mean(r)) for env, r in sorted(summary.expert.items())}
    return doc


def _mean_std_over_covering_runs(runs: list[Curve]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grid (union of steps), mean and std over the runs that reached each step."""
    grid = np.unique(np.concatenate([s for s, _ in runs]))
    ys = np.stack([np.interp(grid, s, v, left=np.nan, right=np.nan) for s, v in runs])
    return grid, np.nanmean(ys, 0), np.nanstd(ys, 0)


def plot_curves(curves: dict, metric_names: dict[str, str], out_dir: Path) -> list[Path]:
    """One PNG per environment: mean ± std over seeds of its metric (`metric_names[env]`)
    against steps, each curve labelled with its number of runs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for env in sorted({e for e, _ in curves}):
        fig, ax = plt.subplots(figsize=(5, 3.5))
        for (e, algo), runs in sorted(curves.items()):
            if e != env:
                continue
            grid, mean, std = _mean_std_over_covering_runs(runs)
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


def json_path_for(out: Path) -> Path:
    """`report.md` -> `report.json` (the JSON twin beside the Markdown)."""
    path = out.with_suffix(".json")
    if path == out:
        raise ValueError(f"out must not be a .json file (the JSON report goes there): {out}")
    return path


def write_report(sweep_dir: Path, out: Path | None = None, metric: str | None = None) -> Path:
    """Write `<sweep>/report.md` (or `out`), its `.json` twin and curve PNGs beside it; returns
    the Markdown path. Raises ValueError (writing nothing) for a `metric` no run reports."""
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise UserError(f"not a directory: {sweep_dir}")
    paths = find_runs(sweep_dir)
    if not paths:
        raise UserError(f"no runs (folders with config.yaml) under {sweep_dir}")
    out = Path(out) if out else sweep_dir / "report.md"
    json_out = json_path_for(out)
    runs = [load_run(p) for p in paths]
    check_metric(runs, metric)
    summary = collect(runs, metric, sweep_dir)
    name = metric or "final metric (mean ± std (seeds))"
    text = f"# Report for {sweep_dir}\n\n{runs_line(summary)}\n\n" + markdown_table(summary, name)
    if last3 := last3_markdown(summary):
        text += "\n" + last3
    text += "\n" + exclusions_markdown(summary)
    pngs = plot_curves(summary.curves, summary.metric_names, out.parent) if summary.curves else []
    if pngs:
        text += "\n" + "\n".join(f"![{p.stem}]({p.name})" for p in pngs) + "\n"
    atomic_write_text(json_out, json.dumps(report_json(summary, sweep_dir), indent=2) + "\n")
    atomic_write_text(out, text)
    return out
