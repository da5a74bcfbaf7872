"""Progress on every long job (issue 41, item 6): `progress: auto` (the default, and every
experiment preset's) draws the bar on a terminal and not in a log file; Keane-Wolpin runs draw
one too."""

from __future__ import annotations

import io

from gac.run.logging import show_progress
from gac.workspace import make_workspace
from tests.conftest import compose_train


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_auto_follows_the_terminal(monkeypatch) -> None:
    monkeypatch.setattr("sys.stderr", io.StringIO())
    assert show_progress("auto") is False and show_progress(None) is False
    monkeypatch.setattr("sys.stderr", _Terminal())
    assert show_progress("auto") is True
    assert show_progress(False) is False and show_progress(True) is True


def test_presets_leave_progress_to_the_terminal() -> None:
    for experiment in ("table2_cpu", "table3_sources_cpu", "reward_reopt_cpu", "table1_t10"):
        env = "kw_edu" if experiment.startswith("table1") else "walker_walk"
        cfg = compose_train([f"experiment={experiment}", f"env={env}"])
        assert cfg.progress == "auto", experiment


def test_a_keane_wolpin_run_shows_its_progress(tmp_path, capsys) -> None:
    cfg = compose_train(["env=kw_edu", "env.horizon=3", "algo=gac", "num_steps=3", "progress=true"])
    make_workspace(cfg, tmp_path).train()
    err = capsys.readouterr().err
    assert "gac on kw_edu" in err and "3/3" in err
