"""`gac-report <sweep> include=<report.json>[,...]`: a report that adds an earlier report's cells.

For results whose run directories are gone (another machine, a cleaned or wiped disk) while the
JSON that gac-report wrote from them is kept: the included report's cells (final values, means
of the last three evaluations, run counts, exclusions, sources, diagnostics) join those of the
sweep's runs, each value kept as it was written, so the table is still computed from real runs.
The included values come first in each cell, then the sweep's (in their run order); curves are
drawn from the sweep's runs only (an included report stores none), and the merged JSON lists
each included file under `"included"`: `[{"report", "sweep", "runs": {env: {algo: n}},
"superseded"}]`. An included run that was incomplete there and is a run directory of the sweep
(killed then, resumed or rerun since) is the same run: only the sweep's copy counts, and
`superseded` lists it.

Refused, naming the file (`UserError`): a file that is missing or not a gac-report JSON, one
with per-demonstrations cells (`by_num_demos`, Figure 2), a protocol setting or an env's metric
that differs from the sweep's (or from another included file's), an expert column without its
demonstration returns (`expert_returns`, written since this option exists), and a run of the
sweep whose final value is already in the included cell (the same run counted twice: two
different runs all but never end on the same float).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from gac.errors import UserError
from gac.report.runs import COUNT_KEYS, INCOMPLETE, Summary

# Protocol entries that may differ between the parts (they are merged) rather than must agree.
_PER_ENV_SETTINGS = ("num_steps", "eval_every_steps")
_REQUIRED_KEYS = ("protocol", "metric", "results", "runs")


def load_report(path: Path) -> dict[str, Any]:
    """A report JSON written by gac-report (UserError if missing, unreadable or of another shape)."""
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UserError(f"included report {path} does not exist") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise UserError(f"included report {path} is not JSON: {err}") from None
    missing = [k for k in _REQUIRED_KEYS if not isinstance(doc, dict) or k not in doc]
    if missing:
        raise UserError(
            f"included report {path} is not a gac-report JSON (no {', '.join(missing)})"
        )
    if doc.get("by_num_demos"):
        raise UserError(
            f"included report {path} has cells per number of demonstrations (Figure 2), "
            "which cannot be merged; report those runs together"
        )
    return doc


def _per_column(value: Any, columns: list[str]) -> dict[str, Any]:
    """A per-env setting as `{column: value}` (a shared value applies to every column)."""
    if isinstance(value, dict):
        return dict(value)
    return dict.fromkeys(columns, value)


def _collapse(by_column: dict[str, Any]) -> Any:
    """`{column: value}` back to the report's form: one value when all columns share it."""
    distinct = {repr(v) for v in by_column.values()}
    return next(iter(by_column.values())) if len(distinct) == 1 else by_column


def merge_protocols(
    ours: dict[str, Any],
    our_columns: dict[str, list[str]],
    theirs: dict[str, Any],
    their_columns: dict[str, list[str]],
    path: Path,
) -> dict[str, Any]:
    """The protocol of the merged report: the seeds' union, the budget and cadence per env and
    column from both, every other setting (and algorithm section per env) equal where both
    record it; UserError naming the setting and both values otherwise."""
    merged = dict(ours)
    for key, value in theirs.items():
        if key == "seeds":
            merged[key] = sorted(set(ours.get("seeds", [])) | set(value))
        elif key in _PER_ENV_SETTINGS:
            per_env = dict(ours.get(key, {}))
            for env, theirs_env in value.items():
                columns = _per_column(theirs_env, their_columns.get(env, []))
                if env in per_env:
                    mine = _per_column(per_env[env], our_columns.get(env, []))
                    for column in sorted(set(mine) & set(columns)):
                        if mine[column] != columns[column]:
                            raise UserError(
                                f"included report {path}: {key} of {env} / {column} is "
                                f"{columns[column]!r}, the sweep's runs have {mine[column]!r}"
                            )
                    columns = {**columns, **mine}
                per_env[env] = _collapse(columns) if columns else theirs_env
            merged[key] = per_env
        elif isinstance(value, dict) and isinstance(ours.get(key), dict) and key != "protocol":
            section = dict(ours[key])  # an algorithm's own section, per env
            for env, setting in value.items():
                if env in section and section[env] != setting:
                    raise UserError(
                        f"included report {path}: {key} settings of {env} differ from the sweep's "
                        f"({setting!r} vs {section[env]!r})"
                    )
                section[env] = setting
            merged[key] = section
        elif key in ours and ours[key] != value:
            raise UserError(
                f"included report {path}: protocol setting {key} is {value!r}, "
                f"the sweep's runs have {ours[key]!r}"
            )
        else:
            merged[key] = value
    return merged


def _check_not_counted_twice(summary: Summary, doc: dict[str, Any], path: Path) -> None:
    for env, cells in doc["results"].items():
        for algo, values in cells.items():
            mine = summary.cells.get((env, algo))
            repeated = sorted(set(values) & set(mine.values)) if mine else []
            if repeated:
                raise UserError(
                    f"included report {path}: {env} / {algo} already holds the final value "
                    f"{repeated[0]!r} of a run of the sweep (the same run counted twice?)"
                )


def _merge_cells(summary: Summary, doc: dict[str, Any]) -> None:
    """Put the included cells' values, counts and last-three means before the sweep's own."""
    last3 = doc.get("results_last3", {})
    for env, cells in doc["runs"].items():
        for algo, counts in cells.items():
            cell = summary.cells[(env, algo)]
            values = [float(v) for v in doc["results"].get(env, {}).get(algo, [])]
            cell.values[:0] = values
            for kind in COUNT_KEYS:
                cell.counts[kind] += int(counts.get(kind, 0))
            theirs = list(last3.get(env, {}).get(algo, [None] * len(values)))
            summary.last3[(env, algo)][:0] = theirs


def _check_metrics(summary: Summary, doc: dict[str, Any], path: Path) -> None:
    for env, key in doc["metric"].items():
        if summary.metric_names.get(env, key) != key:
            raise UserError(
                f"included report {path} reports {key} for {env}, "
                f"the sweep's runs {summary.metric_names[env]}"
            )


def _check_expert(summary: Summary, doc: dict[str, Any], path: Path) -> None:
    for env in doc.get("expert", {}):
        if env not in summary.expert and env not in doc.get("expert_returns", {}):
            raise UserError(
                f"included report {path} has an expert column for {env} without the "
                "demonstrations' returns (expert_returns); report those runs again to include it"
            )


def _merge_expert(summary: Summary, doc: dict[str, Any]) -> None:
    for env, returns in doc.get("expert_returns", {}).items():
        if env in doc.get("expert", {}) and env not in summary.expert:
            summary.expert[env] = [float(r) for r in returns]


def _merge_sources(summary: Summary, doc: dict[str, Any], path: Path) -> None:
    """Add the included cells' source runs; one whose path a sweep's source has but whose
    return differs (a source run trained again) is kept beside it, marked with the report."""
    for env, cells in doc.get("source", {}).items():
        for algo, entries in cells.items():
            known = summary.sources[(env, algo)]
            for entry in entries:
                run = str(entry["run"])
                if run in known and known[run].get("return") != entry.get("return"):
                    known[f"{run} (in {path})"] = {**entry, "report": str(path)}
                else:
                    known.setdefault(run, dict(entry))


def _merge_diagnostics(summary: Summary, doc: dict[str, Any]) -> None:
    for trace, envs in doc.get("diagnostics", {}).items():
        for env, cells in envs.items():
            for algo, stats in cells.items():
                per_run = [
                    dict(zip(stats, row, strict=True)) for row in zip(*stats.values(), strict=True)
                ]
                summary.diagnostics[(trace, env, algo)][:0] = per_run


def superseded_runs(doc: dict[str, Any], sweep_runs: Sequence[Path]) -> list[dict[str, Any]]:
    """The included report's incomplete runs whose run directory is one of the sweep's: the
    same run, killed when that report was written and since resumed or rerun, so only the
    sweep's copy counts."""
    ours = {Path(p).resolve() for p in sweep_runs}
    sweep = Path(doc.get("sweep", "?"))
    return [
        entry
        for entry in doc.get("excluded", [])
        if entry.get("status") == INCOMPLETE and (sweep / entry["run"]).resolve() in ours
    ]


def _merge_excluded(
    summary: Summary, doc: dict[str, Any], path: Path, superseded: list[dict[str, Any]]
) -> None:
    sweep = doc.get("sweep", "?")
    summary.excluded[:0] = [
        {**entry, "run": f"{sweep}/{entry['run']}", "report": str(path)}
        for entry in doc.get("excluded", [])
        if entry not in superseded
    ]
    for entry in superseded:
        summary.cells[(entry["env"], entry["algo"])].counts[INCOMPLETE] -= 1


def include_report(summary: Summary, path: Path, sweep_runs: Sequence[Path] = ()) -> dict[str, Any]:
    """Merge the report JSON at `path` into `summary` (see the module docstring); returns its
    `"included"` entry. `sweep_runs`: the sweep's run directories (an included incomplete run
    among them is superseded). Checks everything before changing `summary`."""
    doc = load_report(path)
    superseded = superseded_runs(doc, sweep_runs)
    our_columns: dict[str, list[str]] = {}
    for env, algo in summary.cells:
        our_columns.setdefault(env, []).append(algo)
    their_columns = {env: sorted(cells) for env, cells in doc["runs"].items()}
    protocol = merge_protocols(summary.protocol, our_columns, doc["protocol"], their_columns, path)
    _check_not_counted_twice(summary, doc, path)
    _check_metrics(summary, doc, path)
    _check_expert(summary, doc, path)
    summary.protocol = protocol
    summary.metric_names.update(doc["metric"])
    _merge_expert(summary, doc)
    _merge_cells(summary, doc)
    _merge_sources(summary, doc, path)
    _merge_diagnostics(summary, doc)
    _merge_excluded(summary, doc, path, superseded)
    runs = {
        env: {
            algo: sum(int(counts.get(k, 0)) for k in COUNT_KEYS) for algo, counts in cells.items()
        }
        for env, cells in doc["runs"].items()
    }
    for entry in superseded:
        runs[entry["env"]][entry["algo"]] -= 1
    included = {"report": str(path), "sweep": doc.get("sweep"), "runs": runs}
    if superseded:
        included["superseded"] = [f"{doc.get('sweep')}/{e['run']}" for e in superseded]
    return included


def included_markdown(included: list[dict[str, Any]]) -> str:
    """The line under the first table saying which cells came from which report file."""
    if not included:
        return ""
    parts = []
    for entry in included:
        n = sum(v for cells in entry["runs"].values() for v in cells.values())
        parts.append(f"{n} runs from `{entry['report']}` (its sweep `{entry['sweep']}`)")
    return (
        "The cells also hold the results of " + "; ".join(parts) + ", as that report wrote "
        "them; the curves show the sweep's own runs only.\n"
    )
