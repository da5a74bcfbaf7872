import json

import pytest
import torch

from gac.run.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from gac.run.logging import MetricsLogger, read_metrics


def test_checkpoint_round_trip_and_atomic_overwrite(tmp_path):
    path = tmp_path / "ckpt" / "latest.pt"
    save_checkpoint(path, {"step": 1, "w": torch.ones(3)})
    save_checkpoint(path, {"step": 2, "w": torch.zeros(3)})
    state = load_checkpoint(path)
    assert state["step"] == 2 and torch.equal(state["w"], torch.zeros(3))
    assert [p.name for p in path.parent.iterdir()] == ["latest.pt"]  # no temp files left


def test_corrupt_and_missing_checkpoints_name_the_file(tmp_path):
    bad = tmp_path / "latest.pt"
    bad.write_bytes(b"\x00garbage")
    with pytest.raises(CheckpointError, match="latest.pt"):
        load_checkpoint(bad)
    with pytest.raises(CheckpointError, match="not found"):
        load_checkpoint(tmp_path / "missing.pt")


def test_logger_writes_jsonl_csv_summary_and_truncates_on_resume(tmp_path):
    logger = MetricsLogger(tmp_path)
    for step in (1, 2, 3):
        logger.log({"train/loss": 1.0 / step, "eval/x": float("nan")}, step)
    logger.truncate_after(2)
    logger.log({"train/loss": 0.1}, 3)
    logger.summary({"eval/reward_mse": 0.5})
    logger.close()
    records = read_metrics(tmp_path / "metrics.jsonl")
    assert [r["step"] for r in records] == [1, 2, 3]
    assert records[0]["eval/x"] is None and records[-1]["train/loss"] == 0.1
    assert json.loads((tmp_path / "metrics.json").read_text()) == {"eval/reward_mse": 0.5}
    assert (tmp_path / "metrics.csv").read_text().splitlines()[0] == "step,train/loss,eval/x"


def test_truncated_last_line_is_skipped(tmp_path):
    (tmp_path / "metrics.jsonl").write_text('{"step": 1, "a": 1}\n{"step": 2, "a"')
    assert read_metrics(tmp_path / "metrics.jsonl") == [{"step": 1, "a": 1}]


def test_json_files_are_standard_json_with_null_for_non_finite_numbers(tmp_path) -> None:
    from gac.run.checkpoint import atomic_write_json, strict_json

    value = {"a": [1.0, float("nan"), float("inf")], "b": (2, {"c": -float("inf")}), "d": "x"}
    assert strict_json(value) == {"a": [1.0, None, None], "b": [2, {"c": None}], "d": "x"}
    atomic_write_json(tmp_path / "v.json", value)
    text = (tmp_path / "v.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text)["a"] == [1.0, None, None]
    assert [p.name for p in tmp_path.iterdir()] == ["v.json"]  # no temporary left
