"""Reading a sweep for `gac-report`: run directories, their status, and the `Summary` of cells,
curves, exclusions and protocol that the report shows (its format: `gac.report.tables`)."""

from __future__ import annotations

import re
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from gac.data.demos import DemonstrationsError
from gac.errors import UserError, warn
from gac.experts import (
    describe_source,
    expert_source_env,
    is_inside,
    resolve_recorded_file,
    reward_digest,
    run_demonstrations,
    snapshot_step,
)
from gac.report.estimates import estimates_doc
from gac.report.plots import Curve
from gac.run.checkpoint import read_json_object
from gac.run.logging import read_metrics
from gac.run.run_dir import (
    HYDRA_DIR,
    METRICS_FINAL,
    METRICS_JSONL,
    RESOLVED_CONFIG,
    REWARD_FILE,
    SOURCE_FILE,
    WANDB_DIR,
    read_run_config,
    reward_snapshot_steps,
)
from gac.run.variants import gac_variant, step_label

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
_SKIPPED_DIRS = {HYDRA_DIR, WANDB_DIR}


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
        source = self.source or {}
        return column_label(
            self.cfg, source.get("algo"), source.get("variant"), source.get("reward_step")
        )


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
    # (env, algo) -> per counted transfer run (a frozen learned reward re-optimised; Table 3 and
    # experiment=reward_reopt_cpu) its `reward_quality` entry
    reward_quality: dict[tuple[str, str], list[dict[str, Any]]] = field(
        default_factory=lambda: defaultdict(list)
    )
    # (env, algo) -> the counted runs' directories
    counted: dict[tuple[str, str], list[Path]] = field(default_factory=lambda: defaultdict(list))
    # env -> algo -> standard errors against the truth and the seeds (gac.report.estimates)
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
    "score",  # GAC's Q-gradient settings on DMC (score=learned_<rl>)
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
ALGO_PROTOCOL_KEYS = {"gac": "algo.dmc"}
# Entries of an algorithm's section that are not settings (filled at run time, or a class path).
UNRECORDED = ("_target_", "obs_shape", "action_dim", "demonstrations", "device", "seed")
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
    e.g. Keane-Wolpin's `algo.kw`; per env from its runs: `{"gac": {"<env>": {algo.dmc}}}`), the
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
            value = {k: v for k, v in value.items() if k not in UNRECORDED}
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
    for cfg_path in sweep_dir.rglob(RESOLVED_CONFIG):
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


def load_runs(paths: list[Path]) -> tuple[list[Run], list[tuple[Path, str]]]:
    """The readable runs of `paths`, and (path, reason) of those whose config.yaml is not a
    readable config (a half-written or hand-edited file): skipped, listed by the report."""
    runs, unreadable = [], []
    for path in paths:
        try:
            run = load_run(path)
        except (UserError, OSError) as exc:
            unreadable.append((path, " ".join(str(exc).split())[:200] or type(exc).__name__))
            continue
        runs.append(run)
    return runs, unreadable


def load_run(run_dir: Path) -> Run:
    """Read a run directory's config, status, final metrics and metric records."""
    final = _read_final(run_dir)
    return Run(
        path=run_dir,
        cfg=read_run_config(run_dir),
        status=run_status(final),
        final=final or {},
        records=read_metrics(run_dir / METRICS_JSONL),
        source=_read_source(run_dir),
    )


def transfer_source_config(cfg):
    """The resolved config of a transfer run's source run (None if unreadable or not a
    transfer)."""
    source = OmegaConf.select(cfg, "algo.source", default=None)
    if not source:
        return None
    try:
        return read_run_config(Path(str(source)))
    except UserError:
        return None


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


def column_label(
    cfg,
    source_algo: str | None = None,
    source_variant: str | None = None,
    reward_step: int | None = None,
) -> str:
    """Column name: the algo, GAC with its score learner and its non-default options
    (`gac.run.variants`); a transfer run (Table 3) by the algorithm whose reward it re-optimised,
    `<algo> reward`, with that source's GAC options (`source_algo`, `source_variant`: from the
    run's source.json, else read from the source run) and, for a reward snapshot of the
    source (`gac-transfer reward=<step>`), `at step <step>`, and a re-optimiser's own initial
    SAC temperature when it overrides the source's; DIRECT from a shipped expert
    (`algo.source=expert:<env>`) `direct (expert)`."""
    algo = cfg.algo.name
    if algo == "transfer":
        if source_algo is None or source_variant is None:  # no source.json: read the source
            source_cfg = transfer_source_config(cfg)
            if source_cfg is not None:
                source_algo = source_algo or str(source_cfg.algo.name)
                source_variant = (
                    gac_variant(source_cfg) if source_variant is None else source_variant
                )
        start = OmegaConf.select(cfg, "algo.dmc.start", default="scratch")
        reward_file = OmegaConf.select(cfg, "algo.reward_file", default=None)
        if reward_step is None and reward_file is not None:
            reward_step = snapshot_step(str(cfg.algo.source), reward_file)
        external = reward_file is not None and reward_step is None and is_external_reward(cfg)
        if external:
            source_algo, source_variant = "external", ""  # the source lends only its settings
        notes = [source_variant] if source_variant else []
        if reward_step is not None:
            notes.append(f"at step {step_label(int(reward_step))}")
        elif reward_file is not None:
            name = Path(str(reward_file)).name
            notes.append(f"reward {reward_set_name(name) if external else name}")
        notes += ["from its policy"] if start == "source" else []
        temperature = OmegaConf.select(cfg, "algo.dmc.sac.init_temperature", default=None)
        if temperature is not None:  # null: the source's (each reward at its own temperature)
            notes.append(f"re-optimised at temperature {temperature}")
        notes += reoptimiser_diagnostics(cfg)
        suffix = f" ({', '.join(notes)})" if notes else ""
        return f"{source_algo or 'transfer'} reward{suffix}"
    if algo == "direct" and expert_source_env(OmegaConf.select(cfg, "algo.source", default="")):
        return "direct (expert)"
    if algo == "gac" and cfg.get("score") is not None:
        variant = gac_variant(cfg)
        return f"gac ({cfg.score.name}{', ' + variant if variant else ''})"
    return algo


def reward_set_name(file_name: str) -> str:
    """An external reward file's name in the report: a trailing `_<digits>` index (one file of a
    released set, `authors_walker_walk_0.pt`) written `_*` (`authors_walker_walk_*.pt`), so the
    set's files pool in one column as the source seeds of a learned reward do."""
    stem, dot, suffix = file_name.rpartition(".")
    match = re.fullmatch(r"(.+)_\d+", stem) if dot else None
    return f"{match.group(1)}_*.{suffix}" if match else file_name


def is_external_reward(cfg) -> bool:
    """Whether a transfer's `algo.reward_file` lies outside its source run (a reference reward
    re-optimised with the source's settings, not a reward the source learned)."""
    reward_file = OmegaConf.select(cfg, "algo.reward_file", default=None)
    source = OmegaConf.select(cfg, "algo.source", default=None)
    if reward_file is None or source is None or expert_source_env(str(source)) is not None:
        return False
    return not is_inside(str(reward_file), str(source))


def reoptimiser_diagnostics(cfg) -> list[str]:
    """A transfer run's changes to the frozen reward or to its SAC (issue 39's diagnostics):
    the (running) mean of the source's snapshots, an ensemble of rewards, a positive affine rescale,
    demonstrations in the replay, a fixed SAC temperature."""
    notes = []
    snapshots = OmegaConf.select(cfg, "algo.dmc.reward_snapshots", default="final")
    if snapshots in ("mean", "running_mean"):
        count = len(reward_snapshot_steps(str(cfg.algo.source)))
        # labelled as the explicit ensemble of the same files is, so that the two pool
        mean = "mean" if snapshots == "mean" else "running mean"
        notes.append(
            f"{mean} of {count} rewards" if count else f"the {mean} of the source's snapshots"
        )
    ensemble = OmegaConf.select(cfg, "algo.dmc.reward_ensemble", default=None)
    if ensemble:
        combine = OmegaConf.select(cfg, "algo.dmc.reward_ensemble_combine", default="mean")
        notes.append(f"{combine} of {len(ensemble) + 1} rewards")
    scale = float(OmegaConf.select(cfg, "algo.dmc.reward_scale", default=1.0))
    shift = float(OmegaConf.select(cfg, "algo.dmc.reward_shift", default=0.0))
    if (scale, shift) != (1.0, 0.0):
        notes.append(f"x {scale:g} {'+' if shift >= 0 else '-'} {abs(shift):g}")
    if OmegaConf.select(cfg, "algo.dmc.demos_in_replay", default=False):
        notes.append("demos in replay")
    if OmegaConf.select(cfg, "algo.dmc.sac.learn_temperature", default=True) is False:
        notes.append("temperature fixed")
    return notes


def demonstration_returns(cfg) -> list[float]:
    """True returns of the demonstrations an imitation run used ([] if none or unreadable)."""
    if cfg.get("demos") is None or cfg.env.get("family") != "dmc":
        return []
    path = resolve_recorded_file(cfg.demos)
    if not path.is_file():
        warn(
            f"the demonstrations {cfg.demos} of a {cfg.env.name} run are not on this machine: "
            "its expert column and normalised scores are left out"
        )
        return []
    try:
        demos = run_demonstrations(cfg, path)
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
    """Raise UserError, listing the available keys, if `metric` is given and no run has it."""
    if metric is None:
        return
    available = metric_keys(runs)
    if metric not in available:
        listed = ", ".join(available) or "none"
        raise UserError(f"no run reports metric {metric!r}; available metrics: {listed}")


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
    else:  # stopped early (incomplete, preempted): where it had got to
        logged = [r for r in run.records if r.get(key) is not None]
        if logged:
            entry["last_step"], entry["last_value"] = logged[-1]["step"], logged[-1][key]
    return entry


def _add_expert(summary: Summary, run: Run, metric: str | None, seen: set[tuple]) -> None:
    """Add the demonstrations' returns of an imitation run, once per demos file and count."""
    recorded = run.cfg.get("demos")
    where = str(resolve_recorded_file(recorded).resolve()) if recorded else None
    demos_key = (run.env, where, str(run.cfg.get("num_demos")), str(run.cfg.get("demo_selection")))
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
        if (quality := reward_quality(run, float(value))) is not None:
            summary.reward_quality[(run.env, label)].append(quality)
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
        summary.sources[(run.env, label)][str(source)] = run.source or described_source(run)


# The final metrics that describe a re-optimised reward (gac.workspaces.dmc.DMCWorkspace)
REWARD_CORRELATION_KEYS = {
    "corr_demos": "eval/reward_corr_demos",
    "corr_replay": "eval/reward_corr_replay",
}
REOPT_ALGOS = ("transfer", "transfer_finetune")


def described_source(run: Run) -> dict[str, Any]:
    """`describe_source` of a run without a source.json, from its config (`algo.source` and
    `algo.reward_file`)."""
    source = str(OmegaConf.select(run.cfg, "algo.source"))
    return describe_source(source, OmegaConf.select(run.cfg, "algo.reward_file", default=None))


def reward_name(source: str, described: dict[str, Any]) -> str:
    """Which reward a transfer run re-optimised, as a row of the by-seed table: an external
    reward's file name (`authors_walker_walk_0.pt`), else its source run's folder name (so a
    source re-optimised from its committed summary and from its outputs/ folder is one row),
    with `@<step>` for one of its snapshots."""
    if described.get("external_reward") and described.get("reward_file"):
        return Path(str(described["reward_file"])).name
    name = Path(source).name
    step = described.get("reward_step")
    return name if step is None else f"{name}@{int(step)}"


def reward_quality(run: Run, value: float) -> dict[str, Any] | None:
    """A transfer run's `{"run", "source", "reward", "seed", "reward_sha256", "reward_step",
    "source_env", "source_return", "return", "return_over_source", "corr_demos", "corr_replay"}`
    (`reward`: `reward_name`; `seed`: the re-optimisation's): its true return `value`
    beside the source run's own and the frozen reward's correlation with the true one on the
    source's demonstrations and on this run's replay (None for other runs); `reward_sha256`
    names the reward itself (`gac.experts.reward_digest`; None when it cannot be read), so
    copies of one reward count as one source."""
    if str(OmegaConf.select(run.cfg, "algo.name", default="")) not in REOPT_ALGOS:
        return None
    source = str(OmegaConf.select(run.cfg, "algo.source"))
    described = run.source or described_source(run)
    source_return = described.get("return")
    digest = described.get("reward_sha256")
    if digest is None:  # a source.json of before the digest: read the reward, if it is here
        reward_file = OmegaConf.select(run.cfg, "algo.reward_file", default=None)
        digest = reward_digest(reward_file or Path(source) / REWARD_FILE)
    entry: dict[str, Any] = {
        "run": run.path.name,
        "source": source,
        "reward": reward_name(source, described),
        "seed": int(OmegaConf.select(run.cfg, "seed", default=0)),
        "reward_sha256": digest,
        "reward_step": described.get("reward_step"),
        "source_env": described.get("env"),
        "source_return": source_return,
        "return": value,
        "return_over_source": (
            value / float(source_return) if source_return and float(source_return) > 0 else None
        ),
    }
    for name, key in REWARD_CORRELATION_KEYS.items():
        entry[name] = None if run.final.get(key) is None else float(run.final[key])
    return entry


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


def cell_notes(cell: Cell) -> str:
    """How many of the cell's runs were left out, by reason: `1 diverged, 2 incomplete`."""
    return ", ".join(f"{cell.counts[k]} {w}" for k, w in _COUNT_WORDS.items() if cell.counts[k])
