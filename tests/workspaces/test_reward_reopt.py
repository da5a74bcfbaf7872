"""A learned reward's test (issue 28): re-optimised from scratch in its source's own env, with
its correlation with the true reward on the source's demonstrations and the re-optimised
replay, and gac-report's "Reward quality" table beside the source's own return."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from gac.commands.transfer_run import transfer_overrides
from gac.workspace import make_workspace
from tests.conftest import CONF_DIR, compose_train
from tests.workspaces.imitation_demos import save_reach_demonstrations

REOPT = ["env=mock_reach", "experiment=smoke", "num_steps=300", "progress=false"]


@pytest.fixture(scope="module")
def gac_source(tmp_path_factory) -> Path:
    """A finished GAC smoke run on mock_reach from two of three saved demonstrations (the
    first alone has a constant true reward: the expert starts at the goal)."""
    root = tmp_path_factory.mktemp("reopt_source")
    demos = save_reach_demonstrations(root / "demos.pt", 3)
    run = root / "gac"
    cfg = compose_train([*REOPT, "algo=gac", f"demos={demos}", "num_demos=2"])
    make_workspace(cfg, run).train()
    return run


def _args(source: Path, **given) -> OmegaConf:
    return OmegaConf.create(
        {
            "run": str(source),
            "env": None,
            "mode": "reward",
            "num_steps": None,
            "seed": None,
            **given,
        }
    )


def test_without_env_the_reward_is_re_optimised_in_the_source_env(gac_source) -> None:
    overrides = transfer_overrides(_args(gac_source), [], CONF_DIR)
    assert "env=mock_reach" in overrides and "algo=transfer" in overrides
    assert "num_steps=300" in overrides  # the source's budget by default
    with_protocol = transfer_overrides(_args(gac_source), ["experiment=reward_reopt_cpu"], CONF_DIR)
    assert not any(o.startswith("num_steps=") for o in with_protocol)  # the protocol's budget
    given = transfer_overrides(
        _args(gac_source, num_steps=50), ["experiment=reward_reopt_cpu"], CONF_DIR
    )
    assert "num_steps=50" in given


def test_the_reopt_protocol_sets_per_env_budgets() -> None:
    for env, steps in (("cartpole_swingup", 50000), ("walker_walk", 150000)):
        cfg = compose_train(
            ["experiment=reward_reopt_cpu", f"env={env}", "algo=transfer", "algo.source=/a/run"]
        )
        assert cfg.num_steps == steps and cfg.rl.eval_every_steps == steps // 10
        assert (cfg.rl.name, cfg.num_threads, cfg.rl.num_final_eval_episodes) == ("cpu", 1, 20)


def test_reward_correlation_on_the_source_demonstrations_is_pearson(tmp_path, gac_source) -> None:
    cfg = compose_train([*REOPT, "algo=transfer", f"algo.source={gac_source}"])
    ws = make_workspace(cfg, tmp_path / "reopt")
    final = ws.train()
    demos = ws.agent.reference_demonstrations()
    assert demos is not None and demos.episode_lengths.numel() == 2  # the source's num_demos
    with torch.no_grad():
        learned = ws.agent.reward_net(demos.obs.float(), demos.action).numpy()
    assert demos.reward.std() > 0
    expected = np.corrcoef(learned, demos.reward.numpy())[0, 1]
    assert final["eval/reward_corr_demos"] == pytest.approx(expected, rel=1e-6, abs=1e-9)
    assert -1.0 <= final["eval/reward_corr_replay"] <= 1.0
    # the source itself reports the same measure of its reward, on its own demonstrations
    source_final = json.loads((gac_source / "metrics.json").read_text())
    assert -1.0 <= source_final["eval/reward_corr_demos"] <= 1.0


def test_a_constant_reward_has_no_correlation_and_it_is_logged_as_null() -> None:
    from gac.report.stats import correlation
    from gac.run.logging import _plain

    assert math.isnan(correlation(np.ones(5), np.arange(5.0)))
    assert _plain(correlation(np.ones(5), np.arange(5.0))) is None
    assert correlation(np.arange(5.0), 2 * np.arange(5.0)) == pytest.approx(1)
    assert correlation(np.arange(5.0), -np.arange(5.0)) == pytest.approx(-1)
    with pytest.raises(ValueError, match="one length"):
        correlation(np.arange(5.0), np.arange(4.0))


def test_the_report_puts_the_reopt_return_beside_the_source_return(tmp_path, gac_source) -> None:
    from gac.report import write_report

    for seed in (0, 1):
        cfg = compose_train(
            [*REOPT, "algo=transfer", f"algo.source={gac_source}", f"seed={seed}", "num_steps=100"]
        )
        make_workspace(cfg, tmp_path / "sweep" / f"seed{seed}").train()
    out = write_report(tmp_path / "sweep")
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    entries = doc["reward_quality"]["mock_reach"]["gac reward"]
    source_return = json.loads((gac_source / "metrics.json").read_text())["eval/episode_reward"]
    assert [e["run"] for e in entries] == ["seed0", "seed1"]
    for entry, value in zip(entries, doc["results"]["mock_reach"]["gac reward"], strict=True):
        assert entry["return"] == value and entry["source_return"] == source_return
        assert entry["source"] == str(gac_source) and entry["source_env"] == "mock_reach"
        if source_return > 0:
            assert entry["return_over_source"] == pytest.approx(value / source_return)
        final = json.loads((tmp_path / "sweep" / entry["run"] / "metrics.json").read_text())
        assert entry["corr_demos"] == final["eval/reward_corr_demos"]
        assert entry["corr_replay"] == final["eval/reward_corr_replay"]
    assert "Reward quality" in out.read_text()
