"""`gac-report <sweep dir>`: a Markdown table of mean ± std over seeds, a JSON twin, curve PNGs.

The runs are read into a `Summary` by `gac.report.runs`; this module writes the tables.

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
also a Markdown table), `reward_quality` (only with transfer runs: `{env: {algo: [{"run",
"source", "reward_sha256", "reward_step", "source_env", "source_return", "return",
"return_over_source", "corr_demos", "corr_replay"}]}}` per counted run, what the frozen reward
taught a fresh SAC beside the source's own return, and the reward's correlation with the true
one on the demonstrations and the re-optimised replay; a Markdown table, and for a source whose
snapshots were re-optimised at several steps a "Reward along its run" table and PNG),
`reward_quality_by_seed` (beside it: `{env: [{"column", "reward", "values": {seed: [final
return]}, "mean"}]}`, each re-optimised reward's runs by re-optimisation seed, also a table),
`expert_returns` (`{env: [true return per demonstration]}`, beside
`expert`), `included` (only with `include=`: the earlier report JSONs whose cells were merged
in, `gac.report.include`) and `estimates` (only when counted runs' theta.json carry standard
errors: coverage of the truth, calibration against the seeds, reward contrasts;
`gac.report.estimates`, also two Markdown tables).
The four counts partition a cell's runs: `finished` counts the finished runs with
the metric (the `n` of the statistics, `len` of the results list), `missing_metric` the finished
runs without it. Values are in the sorted order of the run directories (after those of
included reports). Curves (one PNG per env, `gac.report.plots`) are drawn from finished and
incomplete runs, each run over the steps it reached: the mean over the runs that reached a
step, its band a 95% bootstrap interval of that mean. Figures go beside
the Markdown, named after it unless it is `report.md` (`out=docs/results/table2_cpu.md`:
`table2_cpu_curves_<env>.png`, `table2_cpu_profiles.png`); runs that log a diagnostic trace
(GCL's effective sample size) add one PNG per trace and env, `diagnostics_<trace>_<env>.png`.

Robust statistics (`gac.report.aggregate` on `gac.report.stats`, after Agarwal et al., 2021;
every interval a 95% percentile interval of 2000 bootstrap resamples with seed 0, resampling runs
within each env), over the same counted runs as mean ± std (runs left out stay counted in the
cells):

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
from pathlib import Path
from typing import Any

import numpy as np

from gac.errors import UserError
from gac.report.aggregate import (
    improvement_markdown,
    iqm_markdown,
    report_statistics,
)
from gac.report.estimates import estimates_markdown
from gac.report.formatting import grid, mean_std, number
from gac.report.plots import (
    plot_curves,
    plot_demos,
    plot_diagnostics,
    plot_profiles,
    plot_reward_along_runs,
)
from gac.report.runs import (
    COUNT_KEYS,
    DIVERGED,
    FINISHED,
    MISSING_METRIC,
    Cell,
    Summary,
    cell_notes,
    check_metric,
    collect,
    find_runs,
    load_runs,
    ordered_columns,
    start_key,
)
from gac.run.checkpoint import atomic_write_text
from gac.run.variants import step_label

EXPERT_LABEL = "expert (demos)"


def format_stats(values: list[float], notes: str = "") -> str:
    """`mean ± std (n=N)` (see `gac.report.formatting.mean_std`: the value alone for one run),
    `- (n=0)` without values; `notes` are appended after `; `."""
    n = f"n={len(values)}" + (f"; {notes}" if notes else "")
    return f"{mean_std(values)} ({n})"


def format_cell(cell: Cell | None) -> str:
    """A table cell: the statistics and how many runs were left out, by reason."""
    if cell is None:
        return "-"
    return format_stats(cell.values, cell_notes(cell))


def markdown_table(summary: Summary, metric_name: str) -> str:
    """The table: a row per env, a column per algo (and the expert column when present);
    on its side when there are many columns and few envs (`gac.report.formatting.grid`)."""
    envs = sorted({e for e, _ in summary.cells} | set(summary.expert))
    algos = ordered_columns({a for _, a in summary.cells})
    columns = algos + ([EXPERT_LABEL] if summary.expert else [])

    def cell(env: str, column: str) -> str:
        if column == EXPERT_LABEL:
            expert = summary.expert.get(env)
            return format_stats(expert) if expert else "-"
        return format_cell(summary.cells.get((env, column)))

    return "\n".join(grid(metric_name, envs, columns, cell)) + "\n"


def per_cell_markdown(title: str, values: Mapping[tuple[str, str], list[float | None]]) -> str:
    """A table (env rows, algo columns) of mean ± std of per-run `values`, under `title`
    ("" without values)."""
    envs = sorted({env for env, _ in values})
    algos = ordered_columns({algo for _, algo in values})
    if not envs:
        return ""

    def cell(env: str, algo: str) -> str:
        counted = [v for v in values.get((env, algo), []) if v is not None]
        return format_stats(counted) if counted else "-"

    return "\n".join([title, "", *grid("", envs, algos, cell)]) + "\n"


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
    elif "last_step" in entry:
        why = f"{entry['status']} (last logged {number(entry['last_value'])} at step {entry['last_step']})"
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
            ret = "-" if e["return"] is None else number(float(e["return"]))
            fields = [env, algo, run, e["env"], e["algo"], e["num_demos"], ret]
            lines.append("| " + " | ".join("-" if f is None else str(f) for f in fields) + " |")
    return "\n".join(lines) + "\n"


# reward_quality entries' fields, in the table's column order
QUALITY_COLUMNS = ("source_return", "return", "return_over_source", "corr_demos", "corr_replay")


def reward_quality_markdown(summary: Summary) -> str:
    """Per transfer cell, what its frozen reward teaches a fresh SAC: the re-optimised true
    return beside the source runs' own, their ratio, and the reward's correlation with the
    true one on the demonstrations and on the re-optimised replay ("" without such cells)."""
    if not summary.reward_quality:
        return ""
    lines = [
        "Reward quality (each frozen reward re-optimised by a fresh SAC; mean ± std over the "
        "counted runs; correlations with the true reward at the final evaluation):",
        "",
        "| env | column | n | sources | source return | re-optimised return | "
        "re-optimised / source | corr. on demos | corr. on re-optimised replay |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (env, algo), entries in sorted(summary.reward_quality.items()):
        cells = [
            env,
            algo,
            str(len(entries)),
            str(len({e.get("reward_sha256") or e["source"] for e in entries})),
            *(
                mean_std([float(e[k]) for e in entries if e[k] is not None])
                for k in QUALITY_COLUMNS
            ),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def reward_by_seed(summary: Summary) -> dict[str, list[dict[str, Any]]]:
    """Per env, a row per (transfer column, re-optimised reward): `{"column", "reward",
    "values": {seed: [final return per counted run at that re-optimisation seed]}, "mean"}`
    (`mean` over every run of the row), rows in column then reward order; {} without
    transfer cells. The grid behind "reward X at seeds 0-4 against reward Y at the same seeds"."""
    by_env: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for (env, algo), entries in sorted(summary.reward_quality.items()):
        rows: dict[str, dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
        for e in entries:
            rows[e["reward"]][int(e["seed"])].append(float(e["return"]))
        for reward, seeds in sorted(rows.items()):
            values = [v for runs in seeds.values() for v in runs]
            by_env[env].append(
                {
                    "column": algo,
                    "reward": reward,
                    "values": {str(seed): seeds[seed] for seed in sorted(seeds)},
                    "mean": float(np.mean(values)),
                }
            )
    return dict(by_env)


def reward_by_seed_markdown(by_seed: dict[str, list[dict[str, Any]]]) -> str:
    """`reward_by_seed` as one table per env: a row per reward, a column per re-optimisation
    seed (runs at one seed joined by ' / '), and the row's mean ("" without rows)."""
    parts = []
    for env, rows in sorted(by_seed.items()):
        seeds = sorted({seed for row in rows for seed in row["values"]}, key=int)
        parts += [
            f"Reward quality by re-optimisation seed ({env}; final return of each run, the "
            "row's mean over its runs):",
            "",
            "| column | reward | " + " | ".join(f"seed {s}" for s in seeds) + " | mean |",
            "|---|---|" + "---|" * (len(seeds) + 1),
        ]
        for row in rows:
            cells = [" / ".join(number(v) for v in row["values"].get(seed, [])) for seed in seeds]
            parts.append(
                f"| {row['column']} | {row['reward']} | "
                + " | ".join(cells)
                + f" | {number(row['mean'])} |"
            )
        parts.append("")
    return "\n".join(parts)


def reward_along_runs(summary: Summary) -> dict[tuple[str, str], dict[int, list[dict[str, Any]]]]:
    """The reward-quality entries of reward snapshots (`gac-transfer reward=<step>`), by (env,
    source run) and then by snapshot step; only sources with snapshots at two steps or more."""
    along: dict[tuple[str, str], dict[int, list[dict[str, Any]]]] = defaultdict(dict)
    for (env, _), entries in summary.reward_quality.items():
        for e in entries:
            if e.get("reward_step") is not None:
                along[(env, e["source"])].setdefault(int(e["reward_step"]), []).append(e)
    return {key: dict(sorted(steps.items())) for key, steps in along.items() if len(steps) > 1}


def reward_along_runs_markdown(
    along: dict[tuple[str, str], dict[int, list[dict[str, Any]]]],
) -> str:
    """Per source run with re-optimised snapshots at several steps (`reward_along_runs`), a
    row per step: the source's evaluation then, the re-optimised return and the reward's
    correlation on the demonstrations ("" without such sources)."""
    if not along:
        return ""
    lines = [
        "Reward along its run (each snapshot re-optimised from scratch; mean ± std over runs):",
        "",
        "| env | source run | step | n | source return then | re-optimised return | "
        "corr. on demos |",
        "|---|---|---|---|---|---|---|",
    ]
    for (env, source), steps in sorted(along.items()):
        for step, entries in steps.items():
            cells = [env, source, step_label(step), str(len(entries))]
            for key in ("source_return", "return", "corr_demos"):
                cells.append(mean_std([float(e[key]) for e in entries if e[key] is not None]))
            lines.append("| " + " | ".join(cells) + " |")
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
    if summary.reward_quality:  # {env: {algo: [reward_quality entry per counted run]}}
        quality: dict[str, dict[str, list[dict[str, Any]]]] = defaultdict(dict)
        for (env, algo), entries in sorted(summary.reward_quality.items()):
            quality[env][algo] = entries
        doc["reward_quality"] = dict(quality)
        doc["reward_quality_by_seed"] = reward_by_seed(summary)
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
        raise UserError(f"out must not be a .json file (the JSON report goes there): {out}")
    return path


def write_report(
    sweep_dir: Path,
    out: Path | None = None,
    metric: str | None = None,
    include: Sequence[Path] = (),
) -> Path:
    """Write `<sweep>/report.md` (or `out`, its folder created if missing), its `.json` twin and
    curve PNGs beside it; returns the Markdown path. `include`: earlier report JSONs whose cells
    join the sweep's (`gac.report.include`). Raises ValueError (writing nothing) for a `metric`
    no run reports, UserError (writing nothing) for an included file that cannot be merged."""
    from gac.report.health import health_markdown, health_table
    from gac.report.include import include_report, included_markdown

    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise UserError(f"not a directory: {sweep_dir}")
    paths = find_runs(sweep_dir)
    if not paths and not include:
        raise UserError(f"no runs (folders with config.yaml) under {sweep_dir}")
    out = Path(out) if out else sweep_dir / "report.md"
    json_out = json_path_for(out)
    runs, unreadable = load_runs(paths)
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
    if quality := reward_quality_markdown(summary):
        text += "\n" + quality
    if quality_by_seed := reward_by_seed_markdown(reward_by_seed(summary)):
        text += "\n" + quality_by_seed
    along_runs = reward_along_runs(summary)
    if along := reward_along_runs_markdown(along_runs):
        text += "\n" + along
    if diagnostics := diagnostics_markdown(summary):
        text += "\n" + diagnostics
    health = health_table(runs, sweep_dir)
    if health_text := health_markdown(health):
        text += "\n" + health_text
    if estimates := estimates_markdown(summary.estimates):
        text += "\n" + estimates
    text += "\n" + exclusions_markdown(summary)
    if unreadable:  # skipped, not fatal: one bad config.yaml must not hide a sweep
        text += "\n## Unreadable runs (skipped)\n\n" + "".join(
            f"- {path}: {reason}\n" for path, reason in unreadable
        )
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
    if along_runs:
        pngs += plot_reward_along_runs(along_runs, out.parent, prefix)
    if "aggregate" in stats:
        profiles = plot_profiles(stats["aggregate"]["profiles"], out.parent, prefix)
        pngs += [profiles] if profiles else []
    if pngs:
        text += "\n" + "\n".join(f"![{p.stem}]({p.name})" for p in pngs) + "\n"
    doc = report_json(summary, sweep_dir, stats)
    if health:
        doc["q_gradient_health"] = health
    if included:
        doc["included"] = included
    if unreadable:
        doc["unreadable"] = [{"run": str(path), "reason": reason} for path, reason in unreadable]
    atomic_write_text(json_out, json.dumps(doc, indent=2) + "\n")
    atomic_write_text(out, text)
    return out
