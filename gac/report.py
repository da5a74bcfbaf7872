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
[{"run", "env", "algo", "status", ...}], "expert": {env: mean demo return}, "iqm": ...,
"aggregate": ..., "probability_of_improvement": ..., "source": ...}` (`expert` and `aggregate`
only when there is an expert, `probability_of_improvement` only with a `gac...` column beside
another, `source` only with transfer or DIRECT runs: `{env: {algo: [{"run", "env", "algo",
"num_demos", "return"}]}}`, the source runs each such cell re-used and their own final return,
also a Markdown table), `expert_returns` (`{env: [true return per demonstration]}`, beside
`expert`), `included` (only with `include=`: the earlier report JSONs whose cells were merged
in, `gac.report_include`) and `estimates` (only when counted runs' theta.json carry standard
errors: coverage of the truth, calibration against the seeds, reward contrasts;
`gac.report_estimates`, also two Markdown tables).
The four counts partition a cell's runs: `finished` counts the finished runs with
the metric (the `n` of the statistics, `len` of the results list), `missing_metric` the finished
runs without it. Values are in the sorted order of the run directories (after those of
included reports). Curves (one PNG per env, `gac.report_plots`) are drawn from finished and
incomplete runs, each run over the steps it reached: the mean over the runs that reached a
step, its band a 95% bootstrap interval of that mean. Figures go beside
the Markdown, named after it unless it is `report.md` (`out=docs/results/table2_cpu.md`:
`table2_cpu_curves_<env>.png`, `table2_cpu_profiles.png`); runs that log a diagnostic trace
(GCL's effective sample size) add one PNG per trace and env, `diagnostics_<trace>_<env>.png`.

Robust statistics (`gac.report_stats`, after Agarwal et al., 2021; every interval a 95%
percentile interval of 2000 bootstrap resamples with seed 0, resampling runs within each env),
over the same counted runs as mean ± std (runs left out stay counted in the cells):

- `iqm`: `{env: {algo: {"iqm", "ci": [lo, hi], "n"}}}`, the interquartile mean of the cell's
  results and its interval (`iqm` and `ci` null when `n` is 0); a second Markdown table.
- `aggregate` (with expert returns): `{"normalization": {"low": 0.0, "high": "expert"},
  "envs": [normalised envs], "not_normalized": [envs without a positive expert return],
  "normalized": {env: {algo: [value / expert return per counted run]}}, "iqm": {algo: {"iqm",
  "ci", "n", "envs": [envs pooled]}}, "profiles": {"taus": [...], "algos": {algo: {"fraction",
  "lo", "hi"}}}}`: the IQM of the normalised scores pooled over envs (the table's last row) and
  performance profiles, the fraction of runs with a normalised score above tau (`profiles.png`).
  Without expert returns the envs' scales differ and the Markdown says there is no aggregate.
- `probability_of_improvement`: `{gac column: {other column: {"probability", "ci", "envs",
  "per_env": {env: P}}}}`: P(X > Y), the chance that a counted run of the gac column beats one
  of the other on the same env (ties 1/2; on a metric whose name has mse, loss, error or regret
  lower is better), averaged over the `envs` where both have counted runs (null without one);
  a Markdown table.
- `by_num_demos` (only when the imitation runs use several `num_demos`, Figure 2):
  `{env: {algo: {"<k>": [final value per counted run]}}}`; the cells are then
  `<algo> (<k> demos)` and `demos_<env>.png` plots the final value against k.
- Keane-Wolpin runs of one env at several horizons (`experiment=table1_full`) get a cell per
  horizon, `<algo> (T = <h>)`, so every cell states its horizon; DMC runs of one env with
  different `env.perturb` factors a cell per perturbation, `<algo> (surface_friction x0.05)`
  (`nominal` without factors).
- `results_relative_to_start` (only when counted runs log their metric's start value,
  `eval/init_<name>` beside `eval/<name>`, as Keane-Wolpin's do): `{env: {algo: [final / start
  per such run]}}`, and a Markdown table; Keane-Wolpin's reward MSE grows with the horizon (the
  start's is ~1.4 at T = 10, ~370 at T = 30, ~1700 at T = 50), so cells at different horizons
  compare by this ratio.
- `diagnostics` (only when counted runs log one of `DIAGNOSTIC_KEYS`, e.g. GCL's
  `train/effective_sample_size`): `{key: {env: {algo: {"mean", "min", "last": [per counted
  run]}}}}`, each run's mean, minimum and last logged value of the trace; a Markdown table
  (GCL's importance weights degenerate with the horizon: the cells per T show it).
"""

from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from gac import report_stats
from gac.algos.transfer import SOURCE_FILE, describe_source
from gac.checkpoint import atomic_write_text, read_json_object
from gac.data.demos import DemonstrationsError, load_demonstrations
from gac.errors import UserError
from gac.experts import expert_source_env
from gac.logging import METRICS_FINAL, METRICS_JSONL, read_metrics
from gac.report_estimates import estimates_doc, estimates_markdown
from gac.report_plots import Curve, plot_curves, plot_demos, plot_diagnostics, plot_profiles
from gac.report_stats import BOOTSTRAP_REPS, BOOTSTRAP_SEED, CI_LEVEL

EXPERT_LABEL = "expert (demos)"
NORMALIZATION_LOW = 0.0  # normalised score = (value - 0) / (expert return - 0)
PROFILE_TAUS = 101  # thresholds of the performance profiles
_LOWER_IS_BETTER = ("mse", "loss", "error", "regret")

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
    source: dict[str, Any] | None = None  # source.json of a transfer or DIRECT run

    @property
    def env(self) -> str:
        return str(self.cfg.env.name)

    @property
    def label(self) -> str:
        return column_label(self.cfg, (self.source or {}).get("algo"))


@dataclass
class Cell:
    """One (env, algo) cell: final values of the counted runs and the counts by status."""

    values: list[float] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(COUNT_KEYS, 0))

    def add(self, kind: str, value: float | None = None) -> None:
        self.counts[kind] += 1
        if value is not None:
            self.values.append(value)


@dataclass
class Summary:
    """Everything the report shows, gathered from the runs."""

    cells: dict[tuple[str, str], Cell] = field(default_factory=lambda: defaultdict(Cell))
    expert: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    curves: dict[tuple[str, str], list[Curve]] = field(default_factory=lambda: defaultdict(list))
    metric_names: dict[str, str] = field(default_factory=dict)
    excluded: list[dict[str, Any]] = field(default_factory=list)
    last3: dict[tuple[str, str], list[float]] = field(default_factory=lambda: defaultdict(list))
    # (env, algo) -> per counted run that logs its start (`eval/init_<name>`): final / start
    relative: dict[tuple[str, str], list[float]] = field(default_factory=lambda: defaultdict(list))
    protocol: dict[str, Any] = field(default_factory=dict)
    # (env, algo) -> {number of demonstrations: final values}, when the runs use several
    by_demos: dict[tuple[str, str], dict[int, list[float]]] = field(default_factory=dict)
    # (env, algo) -> {source run dir: describe_source}, for runs built from a source run (Table 3)
    sources: dict[tuple[str, str], dict[str, dict[str, Any]]] = field(
        default_factory=lambda: defaultdict(dict)
    )
    # (key, env, algo) -> per counted run {"mean", "min", "last"} of a DIAGNOSTIC_KEYS trace
    diagnostics: dict[tuple[str, str, str], list[dict[str, float]]] = field(
        default_factory=lambda: defaultdict(list)
    )
    # (key, env, algo) -> per counted run its (steps, values) of that trace, for the figure
    diagnostic_curves: dict[tuple[str, str, str], list[Curve]] = field(
        default_factory=lambda: defaultdict(list)
    )
    # (env, algo) -> the counted runs' directories
    counted: dict[tuple[str, str], list[Path]] = field(default_factory=lambda: defaultdict(list))
    # env -> algo -> standard errors against the truth and the seeds (gac.report_estimates)
    estimates: dict[str, dict[str, Any]] = field(default_factory=dict)


# Settings a results file records as its protocol (values shared by all runs, else the list of
# distinct values); `protocol` is an experiment config's own section (experiment=table2_cpu).
PROTOCOL_KEYS = ("protocol", "num_demos")
# Settings only some env families read (the others' configs carry them unused): the RL preset's
# (DMC and any family without an entry in NON_RL_FAMILIES), Keane-Wolpin's data settings.
RL_PROTOCOL_KEYS = (
    "rl.name",
    "rl.num_eval_episodes",
    "rl.num_final_eval_episodes",
    "rl.seed_steps",
    "rl.batch_size",
    "rl.hidden_dim",
)
NON_RL_FAMILIES = ("kw", "tabular")
FAMILY_PROTOCOL_KEYS = {
    "kw": ("env.table", "env.sigma", "env.num_demos", "env.free", "env.init_noise")
}
# Per-step traces a report summarises per cell when runs log them (`diagnostics`): GCL's
# effective sample size of its importance weights (Table 1's explanation of its error).
DIAGNOSTIC_KEYS = ("train/effective_sample_size",)
# Sections one algorithm reads (unused by the others): recorded per env from that algorithm's runs;
# on Keane-Wolpin every estimator's own `algo.kw` section (optimizer, lr, l2, ...).
ALGO_PROTOCOL_KEYS = {"gac": "rl.gac"}
FAMILY_ALGO_SECTIONS = {"kw": "algo.kw"}


def _algo_name(run: Run) -> str:
    return str(OmegaConf.select(run.cfg, "algo.name"))


def _protocol_keys(run: Run) -> tuple[str, ...]:
    family = run.cfg.env.get("family")
    keys = PROTOCOL_KEYS + FAMILY_PROTOCOL_KEYS.get(family, ())
    return keys if family in NON_RL_FAMILIES else keys + RL_PROTOCOL_KEYS


def _algo_section(run: Run) -> str | None:
    """The config section only this run's algorithm reads: its family's, else (RL) its own."""
    family = run.cfg.env.get("family")
    if family in NON_RL_FAMILIES:
        return FAMILY_ALGO_SECTIONS.get(family)
    return ALGO_PROTOCOL_KEYS.get(_algo_name(run))


def protocol_of(runs: list[Run]) -> dict[str, Any]:
    """The settings behind a report: `PROTOCOL_KEYS` and the run's family's keys (shared value,
    or distinct values), each algorithm's own section (`ALGO_PROTOCOL_KEYS`, or the family's,
    e.g. Keane-Wolpin's `algo.kw`; per env from its runs: `{"gac": {"<env>": {rl.gac}}}`), the
    seeds, and the budget and evaluation cadence per env."""
    values: dict[str, list[Any]] = defaultdict(list)
    sections: dict[str, dict[str, list[Any]]] = defaultdict(lambda: defaultdict(list))
    for run in runs:
        for key in _protocol_keys(run):
            value = OmegaConf.select(run.cfg, key, default=None)
            if isinstance(value, DictConfig):
                value = OmegaConf.to_container(value, resolve=True)
            if value is not None and value not in values[key]:
                values[key].append(value)
        key = _algo_section(run)
        section = OmegaConf.select(run.cfg, key, default=None) if key else None
        if isinstance(section, DictConfig):
            value = OmegaConf.to_container(section, resolve=True)
            if value not in sections[_algo_name(run)][run.env]:
                sections[_algo_name(run)][run.env].append(value)
    doc: dict[str, Any] = {k: v[0] if len(v) == 1 else v for k, v in values.items()}
    for algo, per_env in sections.items():
        doc[algo] = {env: v[0] if len(v) == 1 else v for env, v in per_env.items()}
    doc["seeds"] = sorted({int(run.cfg.get("seed", 0)) for run in runs})
    doc["num_steps"] = per_env_setting(runs, "num_steps")
    doc["eval_every_steps"] = per_env_setting(runs, "rl.eval_every_steps")
    return doc


def per_env_setting(runs: list[Run], key: str) -> dict[str, Any]:
    """`{env: value}` of the setting `key` (None where unset), or `{env: {column: value}}` for an
    env whose runs differ in it (e.g. Table 3's DIRECT runs, 1000 steps, beside 60k-step
    transfers); a column whose own runs differ gives the list of its values."""
    per_env: dict[str, dict[str, list[Any]]] = defaultdict(lambda: defaultdict(list))
    for run in runs:
        value = OmegaConf.select(run.cfg, key, default=None)
        if value not in per_env[run.env][run.label]:
            per_env[run.env][run.label].append(value)
    doc: dict[str, Any] = {}
    for env, by_column in per_env.items():
        values = {label: v[0] if len(v) == 1 else v for label, v in by_column.items()}
        distinct = {repr(v) for v in values.values()}
        doc[env] = next(iter(values.values())) if len(distinct) == 1 else values
    return doc


def trace_summary(run: Run, key: str) -> dict[str, float] | None:
    """`{"mean", "min", "last"}` of the values of `key` the run logged (None if it logged none)."""
    values = [float(r[key]) for r in run.records if r.get(key) is not None]
    if not values:
        return None
    return {"mean": float(np.mean(values)), "min": min(values), "last": values[-1]}


def last_evaluations_mean(run: Run, key: str, count: int = 3) -> float | None:
    """Mean of the run's last `count` logged values of `key` (None if it has fewer)."""
    values = [r[key] for r in run.records if r.get(key) is not None]
    return float(np.mean(values[-count:])) if len(values) >= count else None


def start_key(key: str) -> str:
    """The key of a metric's value at the start: `eval/reward_mse` -> `eval/init_reward_mse`."""
    prefix, _, name = key.rpartition("/")
    return f"{prefix}/init_{name}" if prefix else f"init_{name}"


def relative_to_start(run: Run, key: str) -> float | None:
    """The run's final `key` over its value at the start (`start_key`), None when the run does
    not log a positive start (Keane-Wolpin runs do: their reward MSE's scale grows with the
    horizon, so cells at different T compare by this ratio)."""
    start, final = run.final.get(start_key(key)), run.final.get(key)
    if start is None or final is None or not float(start) > 0:
        return None
    return float(final) / float(start)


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
    return read_json_object(run_dir / METRICS_FINAL)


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
        source=_read_source(run_dir),
    )


def transfer_source_algo(cfg) -> str | None:
    """The algorithm of a transfer run's source run (None if unreadable or not a transfer)."""
    source = OmegaConf.select(cfg, "algo.source", default=None)
    path = Path(str(source)) / "config.yaml" if source else None
    if path is None or not path.is_file():
        return None
    return str(OmegaConf.load(path).algo.name)


def _read_source(run_dir: Path) -> dict[str, Any] | None:
    """The run's `source.json` (what a transfer or DIRECT run was built from), None without."""
    return read_json_object(run_dir / SOURCE_FILE)


# Table 3's column order (the paper's: DIRECT, then the rewards, then the oracle); applied
# when a report has transfer columns, other reports keep alphabetical columns.
TRANSFER_COLUMN_ORDER = ("direct", "direct (expert)", "airl reward", "gcl reward", "gac reward")


def ordered_columns(labels) -> list[str]:
    """The column labels in display order: alphabetical, or (with a Table 3 column among them)
    `TRANSFER_COLUMN_ORDER` first, each by its base label (before a ` (...)` variant), then the
    rest (the SAC oracle) alphabetically."""
    labels = sorted(set(labels))
    if not any(label.startswith("direct") or label.split(" (")[0].endswith(" reward")
               for label in labels):  # fmt: skip
        return labels

    def rank(label: str) -> int:
        for i, name in enumerate(TRANSFER_COLUMN_ORDER):
            if label == name or label.startswith(name + " ("):
                return i
        return len(TRANSFER_COLUMN_ORDER)

    return sorted(labels, key=lambda label: (rank(label), label))


def column_label(cfg, source_algo: str | None = None) -> str:
    """Column name: the algo, GAC with its score learner (and its non-default reward states);
    a transfer run (Table 3) by the algorithm whose reward it re-optimised, `<algo> reward`
    (`source_algo`, from the run's source.json, else read from the source run); DIRECT from a
    shipped expert (`algo.source=expert:<env>`) `direct (expert)`."""
    algo = cfg.algo.name
    if algo == "transfer":
        start = OmegaConf.select(cfg, "algo.dmc.start", default="scratch")
        suffix = " (from its policy)" if start == "source" else ""
        return f"{source_algo or transfer_source_algo(cfg) or 'transfer'} reward{suffix}"
    if algo == "direct" and expert_source_env(OmegaConf.select(cfg, "algo.source", default="")):
        return "direct (expert)"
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


def num_demonstrations(run: Run) -> int | None:
    """The number of demonstrations an imitation run used (None: not an imitation run)."""
    if not run.cfg.get("demos"):
        return None
    return None if run.cfg.get("num_demos") is None else int(run.cfg.num_demos)


def horizon_of(run: Run) -> int | None:
    """The finite horizon of a run's env (`env.horizon`, e.g. Keane-Wolpin's), None without one."""
    value = OmegaConf.select(run.cfg, "env.horizon", default=None)
    return None if value is None else int(value)


def env_variants(run: Run) -> dict[str, str]:
    """Settings that may differ between one env's runs, as cell-label text: the horizon
    (`"horizon": "T = 50"`) and the perturbation factors (`"perturb": "surface_friction x0.05"`;
    `"nominal"` without any)."""
    variants = {}
    if (horizon := horizon_of(run)) is not None:
        variants["horizon"] = f"T = {horizon}"
    perturb = OmegaConf.select(run.cfg, "env.perturb", default=None) or {}
    factors = [f"{k} x{float(v):g}" for k, v in sorted(perturb.items()) if v is not None]
    variants["perturb"] = ", ".join(factors) or "nominal"
    return variants


def _add_run(
    summary: Summary,
    run: Run,
    key: str,
    sweep_dir: Path,
    by_demos: bool = False,
    split: tuple[str, ...] = (),
) -> None:
    """Count the run in its cell, add its final value (if counted) and curve; `by_demos`: the
    runs use several numbers of demonstrations, so the cell is `<algo> (<k> demos)`; `split`:
    the `env_variants` kinds in which the env's runs differ, each appended to the cell's label,
    e.g. `<algo> (T = <h>)`."""
    k = num_demonstrations(run) if by_demos else None
    label = run.label if k is None else f"{run.label} ({k} demos)"
    variants = env_variants(run)
    for kind in split:
        label = f"{label} ({variants.get(kind, f'no {kind}')})"
    cell = summary.cells[(run.env, label)]
    value = run.final.get(key) if run.status == FINISHED else None
    if value is not None:
        cell.add(FINISHED, float(value))
        summary.counted[(run.env, label)].append(run.path)
        summary.last3[(run.env, label)].append(last_evaluations_mean(run, key))
        if (ratio := relative_to_start(run, key)) is not None:
            summary.relative[(run.env, label)].append(ratio)
        for trace in DIAGNOSTIC_KEYS:
            if (traced := trace_summary(run, trace)) is not None:
                summary.diagnostics[(trace, run.env, label)].append(traced)
            if (curve := run_curve(run, trace)) is not None:
                summary.diagnostic_curves[(trace, run.env, label)].append(curve)
        if k is not None:
            summary.by_demos.setdefault((run.env, run.label), {}).setdefault(k, [])
            summary.by_demos[(run.env, run.label)][k].append(float(value))
    else:
        kind = MISSING_METRIC if run.status == FINISHED else run.status
        cell.add(kind if kind in COUNT_KEYS else INCOMPLETE)
        summary.excluded.append(exclusion(run, sweep_dir, key))
    if run.status in (FINISHED, INCOMPLETE) and (curve := run_curve(run, key)) is not None:
        summary.curves[(run.env, label)].append(curve)
    source = OmegaConf.select(run.cfg, "algo.source", default=None)
    if source and str(source) not in summary.sources[(run.env, label)]:
        summary.sources[(run.env, label)][str(source)] = run.source or describe_source(str(source))


def collect(runs: list[Run], metric: str | None, sweep_dir: Path) -> Summary:
    """Gather cells, expert returns, curves, metric names and exclusions from `runs`; runs
    with several numbers of demonstrations (Figure 2) get a cell per number, and
    `summary.by_demos`; an env's runs at several horizons or perturbations a cell per value."""
    summary = Summary()
    seen_demos: set[tuple] = set()
    counts = {num_demonstrations(run) for run in runs} - {None}
    seen: dict[str, dict[str, set[str | None]]] = defaultdict(lambda: defaultdict(set))
    for run in runs:
        variants = env_variants(run)
        for kind in ("horizon", "perturb"):
            seen[run.env][kind].add(variants.get(kind))
    for run in runs:
        _add_expert(summary, run, metric, seen_demos)
        key = run_metric(run, metric)
        summary.metric_names[run.env] = key
        split = tuple(kind for kind, values in seen[run.env].items() if len(values) > 1)
        _add_run(summary, run, key, sweep_dir, by_demos=len(counts) > 1, split=split)
    summary.expert = {env: r for env, r in summary.expert.items() if r}
    summary.protocol = protocol_of(runs)
    summary.estimates = estimates_doc(summary.counted, sweep_dir)
    return summary


def format_stats(values: list[float], notes: str = "") -> str:
    """`mean ± std (n=N)` (sample std; 0 for one value), `- (n=0)` without values; `notes`
    are appended after `; `."""
    n = f"n={len(values)}" + (f"; {notes}" if notes else "")
    if not values:
        return f"- ({n})"
    std = np.std(values, ddof=1) if len(values) > 1 else 0.0
    return f"{np.mean(values):.4g} ± {std:.2g} ({n})"


def cell_notes(cell: Cell) -> str:
    """How many of the cell's runs were left out, by reason: `1 diverged, 2 incomplete`."""
    return ", ".join(f"{cell.counts[k]} {w}" for k, w in _COUNT_WORDS.items() if cell.counts[k])


def format_cell(cell: Cell | None) -> str:
    """A table cell: the statistics and how many runs were left out, by reason."""
    if cell is None:
        return "-"
    return format_stats(cell.values, cell_notes(cell))


def markdown_table(summary: Summary, metric_name: str) -> str:
    """The table: a row per env, a column per algo (and the expert column when present)."""
    envs = sorted({e for e, _ in summary.cells} | set(summary.expert))
    algos = ordered_columns({a for _, a in summary.cells})
    columns = algos + ([EXPERT_LABEL] if summary.expert else [])
    lines = [f"| {metric_name} | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
    for env in envs:
        cells = [format_cell(summary.cells.get((env, algo))) for algo in algos]
        if summary.expert:
            expert = summary.expert.get(env)
            cells.append(format_stats(expert) if expert else "-")
        lines.append(f"| {env} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def per_cell_markdown(title: str, values: Mapping[tuple[str, str], list[float | None]]) -> str:
    """A table (env rows, algo columns) of mean ± std of per-run `values`, under `title`
    ("" without values)."""
    envs = sorted({env for env, _ in values})
    algos = ordered_columns({algo for _, algo in values})
    if not envs:
        return ""
    lines = [title, "", "| | " + " | ".join(algos) + " |", "|---" * (len(algos) + 1) + "|"]
    for env in envs:
        cells = []
        for algo in algos:
            counted = [v for v in values.get((env, algo), []) if v is not None]
            cells.append(format_stats(counted) if counted else "-")
        lines.append(f"| {env} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def last3_markdown(summary: Summary) -> str:
    """A table of the mean over counted runs of each run's last-three-evaluations mean."""
    title = "Mean of the last three evaluations (mean ± std over the same runs):"
    return per_cell_markdown(title, summary.last3)


def relative_markdown(summary: Summary) -> str:
    """A table of the final metric over its value at the start, for runs that log the start."""
    keys = sorted({summary.metric_names[env] for env, _ in summary.relative})
    title = (
        "Final metric relative to the start ("
        + ", ".join(f"{k} / {start_key(k)}" for k in keys)
        + "; mean ± std over the counted runs that log their start):"
    )
    return per_cell_markdown(title, summary.relative)


def describe_exclusion(entry: dict[str, Any]) -> str:
    """One Markdown list item for an excluded run."""
    if entry["status"] == DIVERGED:
        why = f"diverged at step {entry['diverged_step']} ({entry['diverged_quantity']})"
    elif entry["status"] == FINISHED:
        why = f"finished without {entry['missing_metric']}"
    else:
        why = entry["status"]
    return f"- `{entry['run']}` ({entry['env']}, {entry['algo']}): {why}"


def diagnostics_markdown(summary: Summary) -> str:
    """Per cell, the counted runs' mean / min / last of each logged diagnostic trace, as
    mean ± std over runs ("" when no run logs one)."""
    if not summary.diagnostics:
        return ""
    lines = [
        "Diagnostics (per run over its logged steps, then mean ± std over the counted runs):",
        "",
        "| trace | env | column | mean over steps | min | last |",
        "|---|---|---|---|---|---|",
    ]
    for (trace, env, algo), runs in sorted(summary.diagnostics.items()):
        stats = [format_stats([r[k] for r in runs]) for k in ("mean", "min", "last")]
        lines.append(f"| {trace} | {env} | {algo} | " + " | ".join(stats) + " |")
    return "\n".join(lines) + "\n"


def sources_markdown(summary: Summary) -> str:
    """The runs the transfer and DIRECT cells were built from, with their own final return
    ("" without such cells)."""
    if not summary.sources:
        return ""
    lines = [
        "Sources (the runs whose reward or policy a cell re-used):",
        "",
        "| env | column | source run | source env | source algo | demos | source return |",
        "|---|---|---|---|---|---|---|",
    ]
    for (env, algo), entries in sorted(summary.sources.items()):
        for run in sorted(entries):
            e = entries[run]
            ret = "-" if e["return"] is None else f"{float(e['return']):.1f}"
            fields = [env, algo, run, e["env"], e["algo"], e["num_demos"], ret]
            lines.append("| " + " | ".join("-" if f is None else str(f) for f in fields) + " |")
    return "\n".join(lines) + "\n"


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


def lower_is_better(metric: str) -> bool:
    """Whether smaller values of `metric` are better (an MSE, loss, error or regret)."""
    return any(word in metric.rsplit("/", 1)[-1] for word in _LOWER_IS_BETTER)


def interval_doc(interval: report_stats.Interval | None, n: int, key: str = "iqm") -> dict:
    """`{key: estimate, "ci": [lo, hi], "n": n}`, estimate and ci null without runs."""
    if interval is None:
        return {key: None, "ci": None, "n": n}
    return {key: interval.estimate, "ci": [interval.lo, interval.hi], "n": n}


def _bootstrap_iqm(scores: dict[str, list[float]]) -> report_stats.Interval:
    """IQM of `{env: values}` (pooled) and its stratified-bootstrap interval."""
    return report_stats.stratified_bootstrap_ci(
        scores, report_stats.iqm, BOOTSTRAP_REPS, 1 - CI_LEVEL, BOOTSTRAP_SEED
    )


def iqm_doc(summary: Summary) -> dict[str, dict[str, dict[str, Any]]]:
    """`{env: {algo: {"iqm", "ci", "n"}}}` over each cell's counted runs (null without runs)."""
    doc: dict[str, dict[str, dict[str, Any]]] = defaultdict(dict)
    for (env, algo), cell in sorted(summary.cells.items()):
        interval = _bootstrap_iqm({env: cell.values}) if cell.values else None
        doc[env][algo] = interval_doc(interval, len(cell.values))
    return dict(doc)


def normalized_scores(summary: Summary) -> dict[str, dict[str, list[float]]]:
    """`{env: {algo: values / expert return}}` for the envs with a positive expert return."""
    doc: dict[str, dict[str, list[float]]] = defaultdict(dict)
    for (env, algo), cell in sorted(summary.cells.items()):
        expert = float(np.mean(summary.expert[env])) if env in summary.expert else None
        if expert is not None and expert > NORMALIZATION_LOW:
            values = report_stats.normalize(cell.values, NORMALIZATION_LOW, expert)
            doc[env][algo] = [float(v) for v in values]
    return dict(doc)


def profiles_doc(normalized: dict[str, dict[str, list[float]]], algos: list[str]) -> dict:
    """`{"taus", "algos": {algo: {"fraction", "lo", "hi"}}}`: performance profiles of the
    normalised scores pooled over envs (algos without runs are left out of `algos`)."""
    pooled = [v for cells in normalized.values() for values in cells.values() for v in values]
    if not pooled:
        return {"taus": [], "algos": {}}
    taus = np.linspace(min(0.0, min(pooled)), max(1.0, max(pooled)), PROFILE_TAUS)
    doc: dict[str, Any] = {"taus": taus.tolist(), "algos": {}}
    for algo in algos:
        scores = {env: cells[algo] for env, cells in normalized.items() if cells.get(algo)}
        if scores:
            profile = report_stats.performance_profile(
                scores, taus, BOOTSTRAP_REPS, 1 - CI_LEVEL, BOOTSTRAP_SEED
            )
            doc["algos"][algo] = {
                "fraction": profile.fraction.tolist(),
                "lo": profile.lo.tolist(),
                "hi": profile.hi.tolist(),
            }
    return doc


def aggregate_doc(summary: Summary) -> dict[str, Any]:
    """The normalised scores, their IQM over envs per algo and performance profiles (see the
    module docstring); an algo's aggregate covers the envs where it has counted runs."""
    normalized = normalized_scores(summary)
    envs = sorted({env for env, _ in summary.cells})
    algos = ordered_columns({algo for _, algo in summary.cells})
    iqms = {}
    for algo in algos:
        scores = {env: cells[algo] for env, cells in normalized.items() if cells.get(algo)}
        interval = _bootstrap_iqm(scores) if scores else None
        n = sum(len(v) for v in scores.values())
        iqms[algo] = {**interval_doc(interval, n), "envs": sorted(scores)}
    return {
        "normalization": {"low": NORMALIZATION_LOW, "high": "expert"},
        "envs": sorted(normalized),
        "not_normalized": [env for env in envs if env not in normalized],
        "normalized": normalized,
        "iqm": iqms,
        "profiles": profiles_doc(normalized, algos),
    }


def signed_scores(summary: Summary, env: str, algo: str) -> np.ndarray:
    """The cell's counted values, negated where the env's metric is lower-is-better."""
    sign = -1.0 if lower_is_better(summary.metric_names[env]) else 1.0
    return sign * np.array(summary.cells[(env, algo)].values)


def improvement_entry(summary: Summary, x_algo: str, y_algo: str) -> dict[str, Any]:
    """`{"probability", "ci", "envs", "per_env"}`: P(a run of `x_algo` beats one of `y_algo`)
    over the envs where both have counted runs (null estimate and ci without such an env)."""
    envs = sorted(
        env
        for env, algo in summary.cells
        if algo == x_algo and summary.cells[(env, x_algo)].values
        if (env, y_algo) in summary.cells and summary.cells[(env, y_algo)].values
    )
    x = {env: signed_scores(summary, env, x_algo) for env in envs}
    y = {env: signed_scores(summary, env, y_algo) for env in envs}
    entry: dict[str, Any] = {"probability": None, "ci": None, "envs": envs, "per_env": {}}
    if envs:
        interval = report_stats.probability_of_improvement(
            x, y, BOOTSTRAP_REPS, 1 - CI_LEVEL, BOOTSTRAP_SEED
        )
        entry["probability"], entry["ci"] = interval.estimate, [interval.lo, interval.hi]
        entry["per_env"] = {e: report_stats.mann_whitney_fraction(x[e], y[e]) for e in envs}
    return entry


def improvement_doc(summary: Summary) -> dict[str, dict[str, dict[str, Any]]]:
    """`{gac column: {other column: improvement_entry}}` for the columns named `gac...`."""
    algos = ordered_columns({algo for _, algo in summary.cells})
    return {
        gac: {other: improvement_entry(summary, gac, other) for other in algos if other != gac}
        for gac in algos
        if gac.startswith("gac")
    }


def report_statistics(summary: Summary) -> dict[str, Any]:
    """The robust statistics of report.json: `iqm`, and `aggregate` with expert returns,
    `probability_of_improvement` with a gac column beside another column."""
    doc: dict[str, Any] = {"iqm": iqm_doc(summary)}
    if summary.expert:
        doc["aggregate"] = aggregate_doc(summary)
    improvement = improvement_doc(summary)
    if any(improvement.values()):
        doc["probability_of_improvement"] = improvement
    return doc


def format_interval(entry: dict[str, Any], key: str = "iqm", notes: str = "") -> str:
    """`estimate [lo, hi] (n=N; notes)`, `- (n=0; notes)` without an estimate."""
    n = f"n={entry['n']}" + (f"; {notes}" if notes else "")
    if entry[key] is None:
        return f"- ({n})"
    lo, hi = entry["ci"]
    return f"{entry[key]:.4g} [{lo:.4g}, {hi:.4g}] ({n})"


def iqm_markdown(summary: Summary, stats: dict[str, Any]) -> str:
    """The second table: IQM [95% CI] per cell, and the normalised aggregate row over envs."""
    envs = sorted({e for e, _ in summary.cells})
    algos = ordered_columns({a for _, a in summary.cells})
    level = f"{CI_LEVEL:.0%}"
    lines = [
        f"Interquartile mean (IQM: mean of the middle 50% of the counted runs' final values) "
        f"[{level} CI: stratified bootstrap, {BOOTSTRAP_REPS} resamples of the runs within "
        f"each env, seed {BOOTSTRAP_SEED}]:",
        "",
        f"| IQM [{level} CI] | " + " | ".join(algos) + " |",
        "|---" * (len(algos) + 1) + "|",
    ]
    for env in envs:
        cells = []
        for algo in algos:
            cell, entry = summary.cells.get((env, algo)), stats["iqm"][env].get(algo)
            cells.append(format_interval(entry, notes=cell_notes(cell)) if entry else "-")
        lines.append(f"| {env} | " + " | ".join(cells) + " |")
    aggregate = stats.get("aggregate")
    if aggregate is not None and aggregate["envs"]:
        cells = []
        for algo in algos:
            entry = aggregate["iqm"][algo]
            cells.append(format_interval(entry, notes=f"{len(entry['envs'])} envs"))
        lines.append("| all envs (score / expert) | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n" + "\n" + normalization_markdown(aggregate)


def normalization_markdown(aggregate: dict[str, Any] | None) -> str:
    """What the aggregate row normalised, or why there is none."""
    if aggregate is None:
        return (
            "No expert returns: the envs' scores are on different scales and are not "
            "normalised, so there is no aggregate across envs.\n"
        )
    skipped = ", ".join(aggregate["not_normalized"])
    if not aggregate["envs"]:
        return f"No env has a positive expert return ({skipped}): no aggregate across envs.\n"
    text = (
        "Normalised score: final value / the env's expert (demos) return (0: a zero return, "
        f"1: the expert); the last row is the IQM of the normalised scores over the "
        f"{len(aggregate['envs'])} envs with one, pooling each algo's counted runs in the envs "
        "where it has some; the profiles figure shows their performance profiles."
    )
    if skipped:
        text += f" Not in the aggregate (no positive expert return): {skipped}."
    return text + "\n"


def improvement_markdown(stats: dict[str, Any], summary: Summary) -> str:
    """The table of P(row > column) [95% CI] for the gac columns ("" without one)."""
    doc = stats.get("probability_of_improvement")
    if not doc:
        return ""
    others = sorted({o for pairs in doc.values() for o in pairs})
    lower = sorted({m for m in summary.metric_names.values() if lower_is_better(m)})
    better = f" (lower {', '.join(lower)} is better)" if lower else ""
    lines = [
        "Probability of improvement P(row > column): the chance that a counted run of the row "
        f"beats one of the column on the same env{better}, ties counting 1/2, averaged over "
        f"the envs where both have runs [{CI_LEVEL:.0%} CI: stratified bootstrap]:",
        "",
        "| P(X > Y) | " + " | ".join(others) + " |",
        "|---" * (len(others) + 1) + "|",
    ]
    for gac, pairs in doc.items():
        cells = []
        for other in others:
            entry = pairs.get(other)
            if entry is None:
                cells.append("-")
            elif entry["probability"] is None:
                cells.append("- (no common env)")
            else:
                lo, hi = entry["ci"]
                envs = len(entry["envs"])
                cells.append(f"{entry['probability']:.2f} [{lo:.2f}, {hi:.2f}] ({envs} envs)")
        lines.append(f"| {gac} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def report_json(
    summary: Summary, sweep_dir: Path, stats: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The JSON twin of the tables (see the module docstring for its shape); `stats` are
    `report_statistics(summary)`, computed when not given."""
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
    if summary.relative:  # {env: {algo: [final / start per counted run that logs its start]}}
        relative: dict[str, dict[str, list[float]]] = defaultdict(dict)
        for (env, algo), ratios in sorted(summary.relative.items()):
            relative[env][algo] = ratios
        doc["results_relative_to_start"] = dict(relative)
    if summary.expert:
        doc["expert"] = {env: float(np.mean(r)) for env, r in sorted(summary.expert.items())}
        doc["expert_returns"] = {env: list(r) for env, r in sorted(summary.expert.items())}
    if summary.sources:  # {env: {algo: [describe_source per source run]}} (Table 3's rows)
        sources: dict[str, dict[str, list[dict[str, Any]]]] = defaultdict(dict)
        for (env, algo), entries in sorted(summary.sources.items()):
            sources[env][algo] = [entries[run] for run in sorted(entries)]
        doc["source"] = dict(sources)
    if summary.diagnostics:  # {key: {env: {algo: {"mean", "min", "last": [per run]}}}}
        diagnostics: dict[str, dict[str, dict[str, Any]]] = defaultdict(lambda: defaultdict(dict))
        for (trace, env, algo), per_run in sorted(summary.diagnostics.items()):
            diagnostics[trace][env][algo] = {
                k: [r[k] for r in per_run] for k in ("mean", "min", "last")
            }
        doc["diagnostics"] = {k: {e: dict(a) for e, a in v.items()} for k, v in diagnostics.items()}
    if summary.by_demos:  # {env: {algo: {k: [final per run]}}}
        by_demos: dict[str, dict[str, dict[str, list[float]]]] = defaultdict(dict)
        for (env, algo), values in sorted(summary.by_demos.items()):
            by_demos[env][algo] = {str(k): values[k] for k in sorted(values)}
        doc["by_num_demos"] = dict(by_demos)
    if summary.estimates:
        doc["estimates"] = summary.estimates
    doc.update(report_statistics(summary) if stats is None else stats)
    return doc


def png_prefix(out: Path) -> str:
    """`""` for `report.md`, else `<out stem>_`: reports written side by side into one folder
    (docs/results/table2_cpu.md, table3_cpu.md) keep their figures apart."""
    return "" if out.stem == "report" else f"{out.stem}_"


def json_path_for(out: Path) -> Path:
    """`report.md` -> `report.json` (the JSON twin beside the Markdown)."""
    path = out.with_suffix(".json")
    if path == out:
        raise ValueError(f"out must not be a .json file (the JSON report goes there): {out}")
    return path


def write_report(
    sweep_dir: Path,
    out: Path | None = None,
    metric: str | None = None,
    include: Sequence[Path] = (),
) -> Path:
    """Write `<sweep>/report.md` (or `out`, its folder created if missing), its `.json` twin and
    curve PNGs beside it; returns the Markdown path. `include`: earlier report JSONs whose cells
    join the sweep's (`gac.report_include`). Raises ValueError (writing nothing) for a `metric`
    no run reports, UserError (writing nothing) for an included file that cannot be merged."""
    from gac.report_include import include_report, included_markdown

    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise UserError(f"not a directory: {sweep_dir}")
    paths = find_runs(sweep_dir)
    if not paths and not include:
        raise UserError(f"no runs (folders with config.yaml) under {sweep_dir}")
    out = Path(out) if out else sweep_dir / "report.md"
    json_out = json_path_for(out)
    runs = [load_run(p) for p in paths]
    check_metric(runs, metric)
    summary = collect(runs, metric, sweep_dir)
    included = [include_report(summary, Path(path), paths) for path in include]
    name = metric or "final metric (mean ± std (seeds))"
    text = f"# Report for {sweep_dir}\n\n{runs_line(summary)}\n\n"
    if included:
        text += included_markdown(included) + "\n"
    text += markdown_table(summary, name)
    stats = report_statistics(summary)
    text += "\n" + iqm_markdown(summary, stats)
    if improvement := improvement_markdown(stats, summary):
        text += "\n" + improvement
    if last3 := last3_markdown(summary):
        text += "\n" + last3
    if relative := relative_markdown(summary):
        text += "\n" + relative
    if sources := sources_markdown(summary):
        text += "\n" + sources
    if diagnostics := diagnostics_markdown(summary):
        text += "\n" + diagnostics
    if estimates := estimates_markdown(summary.estimates):
        text += "\n" + estimates
    text += "\n" + exclusions_markdown(summary)
    out.parent.mkdir(parents=True, exist_ok=True)
    prefix = png_prefix(out)
    pngs = []
    if summary.curves:
        pngs += plot_curves(summary.curves, summary.metric_names, out.parent, prefix)
    if summary.by_demos:
        pngs += plot_demos(
            summary.by_demos, summary.expert, summary.metric_names, out.parent, prefix
        )
    if summary.diagnostic_curves:
        pngs += plot_diagnostics(summary.diagnostic_curves, out.parent, prefix)
    if "aggregate" in stats:
        profiles = plot_profiles(stats["aggregate"]["profiles"], out.parent, prefix)
        pngs += [profiles] if profiles else []
    if pngs:
        text += "\n" + "\n".join(f"![{p.stem}]({p.name})" for p in pngs) + "\n"
    doc = report_json(summary, sweep_dir, stats)
    if included:
        doc["included"] = included
    atomic_write_text(json_out, json.dumps(doc, indent=2) + "\n")
    atomic_write_text(out, text)
    return out
