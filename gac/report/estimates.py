"""The report's estimates section: standard errors checked against the truth and the seeds.

Runs whose `theta.json` carries standard errors (tabular and Keane-Wolpin `mle`, exact `gac`;
`gac.estimation.inference`) say how precise their estimate is; a report over several seeds can check that
claim two ways, as a simulation study in econometrics would:
- *coverage*: the share of the free parameters whose 95% interval theta_hat +- 1.96 se covers the
  true value (a run knows its truth when it simulated its own data);
- *calibration*: over the seeds of a cell, the mean standard error of each parameter against the
  sample std of its estimates (near 1: the standard errors describe the seed-to-seed spread;
  well below 1: they are too small; well above: the estimates vary less than the data would
  make an optimum vary, as when an optimizer stops near a start shared in part by the seeds, or
  a prior holds them); and the median |theta_hat - truth| / se (0.674 for normal errors).
The reward contrasts a run reports (e.g. the value of a year of college) get their estimate and
standard error per run, their truth and whether the interval covers it.

JSON (`estimates` in report.json): `{env: {algo: {"runs": [run dirs with standard errors],
"not_computed": [{"run", "reason"}], "coverage_sandwich": [share per run], "coverage_bhhh":
[share per run, null where the run has no BHHH errors], "median_abs_z": [per run: median of
|theta_hat - truth| / se, 0.674 under normal errors with these standard errors],
"std_err_over_spread": median over parameters of mean se / std over runs (null below 2 runs),
"contrasts": {name: {"truth", "value": [per run], "std_err_sandwich": [per run],
"std_err_bhhh": [per run], "covered_sandwich": [per run]}}}}}`; coverage and truth are null
without a `theta_true`. Runs merged in from earlier reports (`include=`) bring no estimates.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gac.estimation.inference import Z_95
from gac.report.formatting import number
from gac.run.checkpoint import read_json_object
from gac.run.run_dir import THETA_FILE


@dataclass(frozen=True)
class Estimate:
    """One run's theta.json: estimate, truth (None if unknown) and standard errors by name."""

    run: str
    names: list[str]
    theta_hat: np.ndarray  # (d,)
    theta_true: np.ndarray | None  # (d,)
    std_err_sandwich: np.ndarray  # (d,), NaN where frozen or not computed
    std_err_bhhh: np.ndarray | None  # (d,), None for estimators without a likelihood
    contrasts: dict[str, dict[str, Any]]


def _floats(values: Iterable[float | None]) -> np.ndarray:
    """JSON numbers with null (a frozen parameter) as NaN."""
    return np.array([np.nan if v is None else float(v) for v in values], dtype=np.float64)


def read_estimate(run_dir: Path, label: str) -> Estimate | str | None:
    """The run's estimate with standard errors; the `std_errors` reason (a string) when they
    were not computed; None without a theta.json or standard errors in it."""
    record = read_json_object(Path(run_dir) / THETA_FILE)
    if record is None:
        return None
    if isinstance(record.get("std_errors"), str):
        return record["std_errors"]
    if not isinstance(record.get("std_err_sandwich"), list):
        return None
    truth = record.get("theta_true")
    bhhh = record.get("std_err_bhhh")
    return Estimate(
        run=label,
        names=list(record["names"]),
        theta_hat=_floats(record["theta_hat"]),
        theta_true=_floats(truth) if isinstance(truth, list) else None,
        std_err_sandwich=_floats(record["std_err_sandwich"]),
        std_err_bhhh=_floats(bhhh) if isinstance(bhhh, list) else None,
        contrasts=dict(record.get("contrasts") or {}),
    )


def coverage(theta_hat: np.ndarray, truth: np.ndarray, std_err: np.ndarray) -> float | None:
    """Share of the parameters with a finite, positive standard error whose 95% interval
    theta_hat +- 1.96 se covers the truth (None without such parameters)."""
    used = np.isfinite(std_err) & (std_err > 0)
    if not used.any():
        return None
    return float(np.mean(np.abs(theta_hat[used] - truth[used]) <= Z_95 * std_err[used]))


def std_err_over_spread(estimates: list[Estimate]) -> float | None:
    """Median over the parameters of (mean sandwich se over runs) / (sample std of theta_hat over
    runs), over the parameters whose estimates vary; None with fewer than two runs."""
    if len(estimates) < 2:
        return None
    theta = np.stack([e.theta_hat for e in estimates])
    se = np.stack([e.std_err_sandwich for e in estimates])
    spread = theta.std(axis=0, ddof=1)
    used = np.all(np.isfinite(se), axis=0) & (spread > 0)
    if not used.any():
        return None
    return float(np.median(se[:, used].mean(axis=0) / spread[used]))


def _number(value: Any) -> float | None:
    return None if value is None or not math.isfinite(float(value)) else float(value)


def contrast_truth(estimate: Estimate, weights: dict[str, float]) -> float | None:
    """sum_name weight * theta_true[name] (None without a truth)."""
    if estimate.theta_true is None:
        return None
    index = {name: i for i, name in enumerate(estimate.names)}
    return float(sum(w * estimate.theta_true[index[name]] for name, w in weights.items()))


def _contrasts_doc(estimates: list[Estimate]) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    names = sorted({name for e in estimates for name in e.contrasts})
    for name in names:
        entry: dict[str, Any] = defaultdict(list)
        for e in estimates:
            c = e.contrasts.get(name)
            if c is None:
                continue
            truth = contrast_truth(e, c.get("weights", {}))
            value, se = _number(c.get("value")), _number(c.get("std_err_sandwich"))
            entry["truth"] = truth
            entry["value"].append(value)
            entry["std_err_sandwich"].append(se)
            entry["std_err_bhhh"].append(_number(c.get("std_err_bhhh")))
            covered = None
            if None not in (truth, value, se):
                covered = abs(value - truth) <= Z_95 * se
            entry["covered_sandwich"].append(covered)
        out[name] = dict(entry)
    return out


def _coverage_of(estimate: Estimate, std_err: np.ndarray | None) -> float | None:
    if estimate.theta_true is None or std_err is None:
        return None
    return coverage(estimate.theta_hat, estimate.theta_true, std_err)


def median_abs_z(estimate: Estimate) -> float | None:
    """Median over the free parameters of |theta_hat - truth| / sandwich se: 0.674 when the
    errors are normal with these standard errors (None without a truth)."""
    se = estimate.std_err_sandwich
    used = np.isfinite(se) & (se > 0)
    if estimate.theta_true is None or not used.any():
        return None
    return float(np.median(np.abs(estimate.theta_hat - estimate.theta_true)[used] / se[used]))


def cell_doc(estimates: list[Estimate], not_computed: list[dict[str, str]]) -> dict[str, Any]:
    """One cell's entry of the `estimates` section (see the module doc)."""
    return {
        "runs": [e.run for e in estimates],
        "not_computed": not_computed,
        "coverage_sandwich": [_coverage_of(e, e.std_err_sandwich) for e in estimates],
        "coverage_bhhh": [_coverage_of(e, e.std_err_bhhh) for e in estimates],
        "median_abs_z": [median_abs_z(e) for e in estimates],
        "std_err_over_spread": std_err_over_spread(estimates),
        "contrasts": _contrasts_doc(estimates),
    }


def estimates_doc(
    counted: Mapping[tuple[str, str], list[Path]], sweep_dir: Path
) -> dict[str, dict[str, Any]]:
    """The `estimates` section from the counted run directories of each (env, column) cell;
    cells without standard errors are left out, {} when no run has them."""
    doc: dict[str, dict[str, Any]] = defaultdict(dict)
    for env, algo in sorted(counted):
        found, skipped = [], []
        for run_dir in counted[(env, algo)]:
            label = Path(run_dir).relative_to(sweep_dir).as_posix()
            estimate = read_estimate(run_dir, label)
            if isinstance(estimate, Estimate):
                found.append(estimate)
            elif isinstance(estimate, str):
                skipped.append({"run": label, "reason": estimate})
        if found or skipped:
            doc[env][algo] = cell_doc(found, skipped)
    return dict(doc)


def _share(values: list[float | None]) -> str:
    known = [v for v in values if v is not None]
    if not known:
        return "-"
    text = f"{np.mean(known):.3f}"
    return text if len(known) == 1 else f"{text} ({min(known):.2f}-{max(known):.2f})"


def _fmt(value: float | None) -> str:
    return "-" if value is None else number(value, 3)


def estimates_markdown(doc: dict[str, dict[str, Any]]) -> str:
    """Two tables, the standard errors per cell and the reward contrasts per run ("" without
    estimates)."""
    if not doc:
        return ""
    lines = [
        "Standard errors (runs whose theta.json has them; coverage: share of the free parameters "
        "whose 95% interval covers the truth; median abs z: of |theta_hat - truth| / se, 0.674 if "
        "the se describe the errors; both mean (min-max) over runs; se / seed std: median over "
        "the parameters of the mean sandwich se over the seeds' std of the estimates, near 1 if "
        "the se describe the seed-to-seed spread):",
        "",
        "| env | column | runs | coverage, sandwich | coverage, BHHH | median abs z "
        "| se / seed std | not computed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for env, cells in doc.items():
        for algo, cell in cells.items():
            lines.append(
                f"| {env} | {algo} | {len(cell['runs'])} | {_share(cell['coverage_sandwich'])} "
                f"| {_share(cell['coverage_bhhh'])} "
                f"| {_share(cell['median_abs_z'])} "
                f"| {_fmt(cell['std_err_over_spread'])} | {len(cell['not_computed'])} |"
            )
    rows = [
        (env, algo, name, c)
        for env, cells in doc.items()
        for algo, cell in cells.items()
        for name, c in cell["contrasts"].items()
    ]
    if rows:
        lines += [
            "",
            "Reward contrasts (estimate ± sandwich se per run; covered: runs whose 95% interval "
            "covers the truth):",
            "",
            "| env | column | contrast | truth | estimate ± se per run | covered |",
            "|---|---|---|---|---|---|",
        ]
        for env, algo, name, c in rows:
            per_run = ", ".join(
                f"{_fmt(v)} ± {_fmt(s)}"
                for v, s in zip(c["value"], c["std_err_sandwich"], strict=True)
            )
            known = [k for k in c["covered_sandwich"] if k is not None]
            covered = f"{sum(known)} / {len(known)}" if known else "-"
            lines.append(
                f"| {env} | {algo} | {name} | {_fmt(c['truth'])} | {per_run} | {covered} |"
            )
    return "\n".join(lines) + "\n"
