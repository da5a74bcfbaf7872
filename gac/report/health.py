"""The Q-gradient's health per GAC run (issue 39): how far g_psi's Eq. 4 loss and target norm
rose above their usual level in the logged records, and what the Q-gradient guard
(`gac.score.guard`) did about it. A report lists it for every run that logs the loss, whatever
its status, so a blow-up is on record beside the run's result."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gac.report.formatting import number
from gac.report.runs import Run

LOSS, NORM, SKIPPED = (
    "train/q_gradient_loss",
    "train/q_gradient_target_norm",
    "train/reward_steps_skipped",
)
FACTORS = (20, 100)  # rows above these multiples of the median are counted


def q_gradient_health(run: Run, sweep_dir: Path) -> dict[str, Any] | None:
    """`{run, status, last_step, loss_median, loss_max, loss_max_step, loss_max_ratio,
    rows_above_20x, rows_above_100x, target_norm_max, reward_steps_skipped}` from the run's
    logged records (None if it logs no Q-gradient loss). `reward_steps_skipped` is None for runs
    made before the guard existed."""
    rows = [r for r in run.records if r.get(LOSS) is not None]
    if not rows:
        return None
    losses = np.array([float(r[LOSS]) for r in rows])
    median = float(np.median(losses))
    worst = int(np.argmax(losses))
    skipped = [r[SKIPPED] for r in run.records if r.get(SKIPPED) is not None]
    norms = [float(r[NORM]) for r in rows if r.get(NORM) is not None]
    entry: dict[str, Any] = {
        "run": run.path.relative_to(sweep_dir).as_posix(),
        "status": run.status,
        "last_step": int(rows[-1]["step"]),
        "loss_median": median,
        "loss_max": float(losses[worst]),
        "loss_max_step": int(rows[worst]["step"]),
        "loss_max_ratio": float(losses[worst] / median) if median > 0 else None,
        "target_norm_max": max(norms) if norms else None,
        "reward_steps_skipped": None if not skipped else float(skipped[-1]),
    }
    for factor in FACTORS:
        entry[f"rows_above_{factor}x"] = int((losses > factor * median).sum())
    return entry


def health_table(runs: list[Run], sweep_dir: Path) -> list[dict[str, Any]]:
    """`q_gradient_health` of every run that has it, by run directory."""
    entries = [q_gradient_health(run, sweep_dir) for run in runs]
    return sorted((e for e in entries if e is not None), key=lambda e: e["run"])


def health_markdown(entries: list[dict[str, Any]]) -> str:
    """The table ("" when no run logs a Q-gradient loss)."""
    if not entries:
        return ""
    lines = [
        "Q-gradient health (g_psi's Eq. 4 loss in the logged records; the guard's skipped "
        "reward steps, '-' for runs made before it):",
        "",
        "| run | status | to step | loss median | loss max (step) | max / median | rows > 20x "
        "| rows > 100x | target norm max | reward steps skipped |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for e in entries:
        ratio = "-" if e["loss_max_ratio"] is None else f"{e['loss_max_ratio']:.0f}"
        norm = "-" if e["target_norm_max"] is None else number(e["target_norm_max"])
        skipped = "-" if e["reward_steps_skipped"] is None else f"{e['reward_steps_skipped']:.0f}"
        lines.append(
            f"| {e['run']} | {e['status']} | {e['last_step']} | {number(e['loss_median'])} | "
            f"{number(e['loss_max'])} ({e['loss_max_step']}) | {ratio} | {e['rows_above_20x']} | "
            f"{e['rows_above_100x']} | {norm} | {skipped} |"
        )
    return "\n".join(lines) + "\n"
