"""The report's Q-gradient health table (gac.report.health): median, maximum and its step,
rows above 20x and 100x the median, the target norm's maximum and the guard's skipped reward
steps, for every run that logs g's loss whatever its status."""

from __future__ import annotations

from pathlib import Path

import pytest
from omegaconf import OmegaConf

from gac.report.health import health_markdown, health_table, q_gradient_health
from gac.report.runs import Run


def _run(name: str, losses: list[float], skipped: float | None = None, status="finished") -> Run:
    records = []
    for i, loss in enumerate(losses):
        record = {"step": 1000 * (i + 1), "train/q_gradient_loss": loss}
        record["train/q_gradient_target_norm"] = 10.0 * loss
        if skipped is not None:
            record["train/reward_steps_skipped"] = skipped if i == len(losses) - 1 else 0.0
        records.append(record)
    records.append({"step": 99_000, "eval/episode_reward": 5.0})  # other records are ignored
    return Run(Path("/sweep") / name, OmegaConf.create({}), status, {}, records)


def test_a_blow_up_is_measured_against_the_median() -> None:
    losses = [1.0] * 40 + [30.0, 500.0] + [1.0] * 10
    entry = q_gradient_health(_run("a", losses, skipped=3.0), Path("/sweep"))
    assert entry["loss_median"] == 1.0 and entry["loss_max"] == 500.0
    assert (entry["loss_max_step"], entry["loss_max_ratio"]) == (42_000, 500.0)
    assert (entry["rows_above_20x"], entry["rows_above_100x"]) == (2, 1)
    assert entry["target_norm_max"] == pytest.approx(5000.0)
    assert entry["reward_steps_skipped"] == 3.0 and entry["last_step"] == 52_000


def test_runs_without_the_loss_are_left_out_and_old_runs_show_no_guard() -> None:
    quiet = Run(Path("/sweep/q"), OmegaConf.create({}), "finished", {}, [{"step": 1}])
    old = _run("old", [1.0, 2.0], status="incomplete")
    table = health_table([quiet, old], Path("/sweep"))
    assert [e["run"] for e in table] == ["old"] and table[0]["reward_steps_skipped"] is None
    text = health_markdown(table)
    assert "| old | incomplete | 2000 |" in text and text.rstrip().endswith("| - |")
    assert health_markdown([]) == ""
