"""`score.precision`: auto never picks a precision that measures slower; bf16 without native
support is warned about; the learner runs in the precision it resolved."""

from __future__ import annotations

import pytest
import torch

from gac.errors import SettingError
from gac.score import precision as prec
from gac.score.learner import ScoreLearner


def test_auto_takes_bf16_only_where_it_measures_faster(monkeypatch) -> None:
    prec._CHOICES.clear()
    times = {"float32": 1.0, "bfloat16": 0.5}
    monkeypatch.setattr(prec, "time_output_layer", lambda d, p, *a, **k: times[p])
    cpu = torch.device("cpu")
    assert prec.resolve_precision("auto", cpu, 8, 16, 32) == "bfloat16"
    times.update(bfloat16=0.95)  # within the margin: not worth it
    prec._CHOICES.clear()
    assert prec.resolve_precision("auto", cpu, 8, 16, 32) == "float32"
    times.update(bfloat16=37.0)  # emulated bf16
    prec._CHOICES.clear()
    assert prec.resolve_precision("auto", cpu, 8, 16, 32) == "float32"
    entry = prec.measured_choices()["cpu 8x16->32"]
    assert entry == {"chosen": "float32", "float32_ms": 1000.0, "bfloat16_ms": 37000.0}
    times.update(bfloat16=0.1)  # decided once per process and size
    assert prec.resolve_precision("auto", cpu, 8, 16, 32) == "float32"
    prec._CHOICES.clear()


def test_auto_measures_for_real_and_the_learner_uses_its_choice() -> None:
    prec._CHOICES.clear()
    learner = ScoreLearner(4, 2, 20, 0.9, hidden_dim=16, use_score_net=False, precision="auto")
    ((key, entry),) = prec.measured_choices().items()
    assert key == f"cpu {256}x16->20" and learner.precision == entry["chosen"]
    fastest = min(("float32", "bfloat16"), key=lambda p: entry[f"{p}_ms"])
    if learner.precision == "bfloat16":
        assert fastest == "bfloat16"
    prec._CHOICES.clear()


def test_bf16_without_native_support_is_kept_with_a_warning(monkeypatch, capsys) -> None:
    monkeypatch.setattr(prec, "native_bf16", lambda device: False)
    assert prec.resolve_precision("bfloat16", torch.device("cpu"), 8, 16, 32) == "bfloat16"
    assert "without native bf16" in capsys.readouterr().err
    with pytest.raises(SettingError, match="precision must be one of"):
        prec.resolve_precision("fp16", torch.device("cpu"), 8, 16, 32)
