"""The robust statistics of a report (the report's `iqm`, `aggregate` and
`probability_of_improvement`) and their Markdown: IQM intervals per cell, expert-normalised
aggregates with performance profiles, and the probability that a GAC column beats another."""

from __future__ import annotations

from collections import defaultdict
from typing import Any

import numpy as np

from gac.report import stats as report_stats
from gac.report.formatting import grid, number
from gac.report.runs import Summary, cell_notes, ordered_columns
from gac.report.stats import BOOTSTRAP_REPS, BOOTSTRAP_SEED, CI_LEVEL

NORMALIZATION_LOW = 0.0  # normalised score = (value - 0) / (expert return - 0)
PROFILE_TAUS = 101  # thresholds of the performance profiles
_LOWER_IS_BETTER = ("mse", "loss", "error", "regret")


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
    """`estimate [lo, hi] (n=N; notes)` (the estimate alone for one run), `- (n=0; notes)`
    without an estimate."""
    n = f"n={entry['n']}" + (f"; {notes}" if notes else "")
    if entry[key] is None:
        return f"- ({n})"
    if entry["n"] == 1:
        return f"{number(entry[key])} ({n})"
    lo, hi = entry["ci"]
    return f"{number(entry[key])} [{number(lo)}, {number(hi)}] ({n})"


AGGREGATE_ROW = "all envs (score / expert)"


def iqm_markdown(summary: Summary, stats: dict[str, Any]) -> str:
    """The second table: IQM [95% CI] per cell, and the normalised aggregate row over envs."""
    envs = sorted({e for e, _ in summary.cells})
    algos = ordered_columns({a for _, a in summary.cells})
    level = f"{CI_LEVEL:.0%}"
    aggregate = stats.get("aggregate")
    rows = envs + ([AGGREGATE_ROW] if aggregate is not None and aggregate["envs"] else [])

    def cell(env: str, algo: str) -> str:
        if env == AGGREGATE_ROW:
            entry = aggregate["iqm"][algo]
            return format_interval(entry, notes=f"{len(entry['envs'])} envs")
        entry = stats["iqm"][env].get(algo)
        return (
            format_interval(entry, notes=cell_notes(summary.cells.get((env, algo))))
            if entry
            else "-"
        )

    lines = [
        f"Interquartile mean (IQM: mean of the middle 50% of the counted runs' final values) "
        f"[{level} CI: stratified bootstrap, {BOOTSTRAP_REPS} resamples of the runs within "
        f"each env, seed {BOOTSTRAP_SEED}]:",
        "",
        *grid(f"IQM [{level} CI]", rows, algos, cell),
    ]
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
    """P(X > Y) [95% CI] for each gac column X against each other column Y that shares an env
    with it, one pair per row ("" without such a pair); the pairs without a common env are
    counted, not listed."""
    doc = stats.get("probability_of_improvement")
    if not doc:
        return ""
    lower = sorted({m for m in summary.metric_names.values() if lower_is_better(m)})
    better = f" (lower {', '.join(lower)} is better)" if lower else ""
    rows, apart = [], 0
    for gac, pairs in doc.items():
        for other, entry in sorted(pairs.items()):
            if entry["probability"] is None:
                apart += 1
                continue
            lo, hi = entry["ci"]
            interval = f"{entry['probability']:.2f} [{lo:.2f}, {hi:.2f}]"
            rows.append(f"| {gac} | {other} | {interval} | {len(entry['envs'])} |")
    if not rows:
        return ""
    lines = [
        "Probability of improvement P(X > Y): the chance that a counted run of X "
        f"beats one of Y on the same env{better}, ties counting 1/2, averaged over "
        f"the envs where both have runs [{CI_LEVEL:.0%} CI: stratified bootstrap]"
        + (f"; {apart} pairs without a common env are left out" if apart else "")
        + ":",
        "",
        "| X | Y | P(X > Y) [95% CI] | envs |",
        "|---|---|---|---|",
        *rows,
    ]
    return "\n".join(lines) + "\n"
