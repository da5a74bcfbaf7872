"""Results that work anywhere (issue 41, item 4): a run records the shipped demonstrations by
name (`expert:<env>`), never this machine's path; a config recorded with another machine's path
into gac/experts still finds this install's file; a file a report needs that is gone is a
warning, not a silently missing column; and nothing committed under docs/results holds an
absolute path."""

from __future__ import annotations

import re
from pathlib import Path

from omegaconf import OmegaConf

from gac.experts import DEMOS_FILE, EXPERTS_DIR, resolve_recorded_file
from gac.report.runs import demonstration_returns
from gac.workspace import make_workspace
from tests.conftest import compose_train

ROOT = Path(__file__).resolve().parent.parent
ABSOLUTE = re.compile(r"(?<![\w.:])/(?:work|home|root|tmp|Users|mnt|scratch)/\S")


def test_nothing_committed_under_docs_results_holds_an_absolute_path() -> None:
    offenders = [
        str(p.relative_to(ROOT))
        for p in (ROOT / "docs" / "results").rglob("*")
        if p.is_file()
        and p.suffix in (".json", ".jsonl", ".yaml", ".md", ".csv")
        and ABSOLUTE.search(p.read_text(errors="replace"))
    ]
    assert not offenders, offenders


def test_committed_reports_show_no_std_of_one_value_and_no_scientific_deviations() -> None:
    unreadable = re.compile(r"± 0 \(n=1\)|± -?[0-9.]+e[-+][0-9]+")
    offenders = [
        str(p.relative_to(ROOT))
        for p in (ROOT / "docs" / "results").rglob("*.md")
        if unreadable.search(p.read_text())
    ]
    assert not offenders, offenders


def test_shipped_demonstrations_are_recorded_by_name(tmp_path) -> None:
    cfg = compose_train(["env=cartpole_swingup", "algo=bc", "experiment=smoke", "num_steps=20"])
    ws = make_workspace(cfg, tmp_path / "run")
    ws.train()
    recorded = OmegaConf.load(tmp_path / "run" / "config.yaml").demos
    assert recorded == "expert:cartpole_swingup"
    assert resolve_recorded_file(recorded) == EXPERTS_DIR / "cartpole_swingup" / DEMOS_FILE
    assert len(demonstration_returns(OmegaConf.load(tmp_path / "run" / "config.yaml"))) == 10


def test_another_machines_path_into_gac_experts_is_this_installs_file() -> None:
    old = "/somewhere/else/checkout/gac/experts/walker_walk/demos_10.pt"
    assert resolve_recorded_file(old) == EXPERTS_DIR / "walker_walk" / DEMOS_FILE
    assert resolve_recorded_file("my/own/demos.pt") == Path("my/own/demos.pt")


def test_a_missing_demonstrations_file_is_a_warning(capsys) -> None:
    cfg = OmegaConf.create(
        {"demos": "/gone/demos.pt", "env": {"family": "dmc", "name": "walker_walk"}, "seed": 0}
    )
    assert demonstration_returns(cfg) == []
    err = capsys.readouterr().err
    assert err.startswith("warning: ") and "/gone/demos.pt" in err and "expert column" in err
