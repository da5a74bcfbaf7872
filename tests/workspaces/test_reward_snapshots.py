"""A learned reward along its run (issue 28): `rl.reward_snapshot_every_steps` saves it every k
steps as `rewards/reward_<step>.pt`, and `gac-transfer reward=<step>` re-optimises one of them,
labelled by its step in source.json and gac-report."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from gac.algos.reward_file import load_reward_file
from gac.commands.transfer_run import transfer_overrides
from gac.errors import UserError
from gac.experts import describe_source
from gac.run.logging import read_metrics
from gac.run.run_dir import reward_snapshot_path, reward_snapshot_steps
from gac.workspace import config_differences, make_workspace
from tests.conftest import CONF_DIR, compose_train
from tests.workspaces.imitation_demos import save_reach_demonstrations

SMOKE = ["env=mock_reach", "experiment=smoke", "progress=false"]
SNAPSHOTS = ["rl.reward_snapshot_every_steps=100"]


@pytest.fixture(scope="module")
def source(tmp_path_factory) -> Path:
    """A finished GAC smoke run on mock_reach, 400 steps, its reward saved every 100."""
    root = tmp_path_factory.mktemp("snapshot_source")
    demos = save_reach_demonstrations(root / "demos.pt", 3)
    run = root / "gac"
    cfg = compose_train(
        [*SMOKE, "algo=gac", f"demos={demos}", "num_demos=2", "num_steps=400", *SNAPSHOTS]
    )
    make_workspace(cfg, run).train()
    return run


def _state(path: Path) -> dict[str, torch.Tensor]:
    return load_reward_file(path).state_dict()


def _equal(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_the_reward_is_saved_every_k_steps_and_the_last_is_the_final(source) -> None:
    assert reward_snapshot_steps(source) == [100, 200, 300, 400]
    assert _equal(_state(reward_snapshot_path(source, 400)), _state(source / "reward.pt"))
    # the reward learns between snapshots (GAC's reward steps start after the warm-up)
    assert not _equal(_state(reward_snapshot_path(source, 100)), _state(source / "reward.pt"))


def test_no_snapshots_by_default(tmp_path) -> None:
    cfg = compose_train([*SMOKE, "algo=sac", "num_steps=200"])
    assert cfg.rl.reward_snapshot_every_steps is None
    make_workspace(cfg, tmp_path / "sac").train()
    assert reward_snapshot_steps(tmp_path / "sac") == []


def test_the_snapshot_cadence_may_change_on_resume_and_a_new_null_key_is_no_difference() -> None:
    saved = {"rl": {"lr": 1e-3, "reward_snapshot_every_steps": None}, "algo": {"name": "gac"}}
    requested = {"rl": {"lr": 1e-3, "reward_snapshot_every_steps": 500}, "algo": {"name": "gac"}}
    assert config_differences(saved, requested) == []
    # a run started before an option existed resumes at the option's null default ...
    older = {"rl": {"lr": 1e-3}, "algo": {"name": "transfer"}}
    assert (
        config_differences(older, {**older, "algo": {"name": "transfer", "reward_file": None}})
        == []
    )
    # ... or false (a switch added later, off) ...
    assert config_differences(older, {**older, "algo": {"name": "transfer", "x": False}}) == []
    # ... but not at another value of it, nor where both configs hold the key
    changed = {**older, "algo": {"name": "transfer", "reward_file": "/a/reward.pt"}}
    assert config_differences(older, changed) == ["algo.reward_file"]
    assert config_differences({**older, "algo": {"name": "transfer", "x": 0}}, older) == ["algo.x"]
    both = {"algo": {"x": False}}, {"algo": {"x": None}}
    assert config_differences(*both) == ["algo.x"]


def _args(run: Path, **given) -> OmegaConf:
    base = {"run": str(run), "env": None, "mode": "reward", "num_steps": None, "seed": None}
    return OmegaConf.create({**base, "reward": None, **given})


def test_gac_transfer_reward_names_a_snapshot_by_step_or_a_file(source, tmp_path) -> None:
    by_step = transfer_overrides(_args(source, reward=200), [], CONF_DIR)
    assert f"algo.reward_file={reward_snapshot_path(source, 200).resolve()}" in by_step
    assert not any(
        o.startswith("algo.reward_file") for o in transfer_overrides(_args(source), [], CONF_DIR)
    )
    path = reward_snapshot_path(source, 300)
    by_file = transfer_overrides(_args(source, reward=str(path)), [], CONF_DIR)
    assert f"algo.reward_file={path.resolve()}" in by_file
    with pytest.raises(UserError, match="no reward at step 250; it has 100, 200, 300, 400"):
        transfer_overrides(_args(source, reward=250), [], CONF_DIR)
    with pytest.raises(UserError, match="no such reward file"):
        transfer_overrides(_args(source, reward=str(tmp_path / "gone.pt")), [], CONF_DIR)
    with pytest.raises(UserError, match="mode=direct has none"):
        transfer_overrides(_args(source, reward=200, mode="direct"), [], CONF_DIR)


def test_a_snapshot_is_re_optimised_and_labelled_by_its_step(source, tmp_path) -> None:
    from gac.report import write_report

    file = reward_snapshot_path(source, 200)
    run = tmp_path / "sweep" / "at200"
    cfg = compose_train(
        [
            *SMOKE,
            "algo=transfer",
            f"algo.source={source}",
            f"algo.reward_file={file}",
            "num_steps=100",
        ]  # fmt: skip
    )
    ws = make_workspace(cfg, run)
    assert _equal(ws.agent.reward_net.state_dict(), _state(file))
    ws.train()
    entry = json.loads((run / "source.json").read_text())
    at_200 = [r for r in read_metrics(source / "metrics.jsonl") if r.get("step") == 200]
    source_eval = next(r["eval/episode_reward"] for r in at_200 if "eval/episode_reward" in r)
    assert (entry["reward_step"], entry["return"]) == (200, source_eval)  # the source then
    final = json.loads((source / "metrics.json").read_text())["eval/episode_reward"]
    assert "reward_step" not in describe_source(str(source))  # the run's reward.pt: its final
    assert describe_source(str(source))["return"] == final
    write_report(tmp_path / "sweep")
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    assert list(doc["results"]["mock_reach"]) == ["gac reward (at step 200)"]
    quality = doc["reward_quality"]["mock_reach"]["gac reward (at step 200)"][0]
    assert quality["source_return"] == source_eval
    (run / "source.json").unlink()  # without it the report reads the same from the config
    write_report(tmp_path / "sweep")
    again = json.loads((tmp_path / "sweep" / "report.json").read_text())
    assert again["reward_quality"]["mock_reach"]["gac reward (at step 200)"][0] == quality
    with pytest.raises(UserError, match="not found"):
        make_workspace(
            compose_train(
                [
                    *SMOKE,
                    "algo=transfer",
                    f"algo.source={source}",
                    f"algo.reward_file={tmp_path / 'gone.pt'}",
                ]  # fmt: skip
            ),
            tmp_path / "bad",
        ).train()


RESTARTS = ["algo.dmc.sac_reset_every_steps=150", "algo.dmc.sac_reset_clears_replay=true"]


def test_a_restart_with_an_empty_replay_learns_from_scratch_and_resumes_exactly(tmp_path) -> None:
    """`algo.dmc.sac_reset_clears_replay`: at each restart (150, 300) the replay is emptied and
    the seed steps (100) come again; a run stopped in those seed steps resumes in them."""
    demos = save_reach_demonstrations(tmp_path / "demos.pt", 2)
    base = [*SMOKE, "algo=gac", f"demos={demos}", "num_demos=2", *RESTARTS]
    whole = make_workspace(compose_train([*base, "num_steps=400"]), tmp_path / "whole")
    whole.train()
    assert len(whole.replay) == 400 - 300  # emptied at the last restart
    assert whole.update_start_step == 300 + 100
    stopped = make_workspace(compose_train([*base, "num_steps=200"]), tmp_path / "split")
    stopped.train()  # stops at 200, inside the seed steps after the restart at 150
    assert stopped.update_start_step == 250 and len(stopped.replay) == 50
    resumed = make_workspace(compose_train([*base, "num_steps=400"]), tmp_path / "split")
    resumed.train()
    assert _equal(
        _state(tmp_path / "split" / "reward.pt"), _state(tmp_path / "whole" / "reward.pt")
    )
    cfg = compose_train(base)
    assert cfg.algo.dmc.sac_reset_clears_replay is True
    from gac.report.runs import column_label

    assert column_label(cfg) == "gac (learned, SAC reset every 150, an empty replay at each reset)"


@pytest.mark.parametrize(
    ("experiment", "env"),
    [("table2_cpu", "cartpole_swingup"), ("table3_sources_cpu", "walker_walk")],
)
def test_the_source_protocols_save_the_reward_at_every_evaluation(experiment, env) -> None:
    cfg = compose_train([f"experiment={experiment}", f"env={env}", "algo=gac"])
    assert cfg.rl.reward_snapshot_every_steps == cfg.rl.eval_every_steps == cfg.num_steps // 10


def test_copies_of_one_reward_count_as_one_source(source, tmp_path) -> None:
    """Two re-optimisations of one reward, from its run and from a copy of that run, are one
    source in the report's Reward quality table; a snapshot is another reward."""
    import shutil

    from gac.experts import reward_digest
    from gac.report import write_report

    copy = tmp_path / "copy"
    shutil.copytree(source, copy)
    for name, src, extra in (
        ("from_run", source, []),
        ("from_copy", copy, []),
        ("at100", source, [f"algo.reward_file={reward_snapshot_path(source, 100)}"]),
    ):
        cfg = compose_train(
            [*SMOKE, "algo=transfer", f"algo.source={src}", "num_steps=100", *extra]
        )
        make_workspace(cfg, tmp_path / "sweep" / name).train()
    described = json.loads((tmp_path / "sweep" / "from_copy" / "source.json").read_text())
    assert described["reward_sha256"] == reward_digest(source / "reward.pt") is not None
    assert reward_digest(reward_snapshot_path(source, 100)) != described["reward_sha256"]
    write_report(tmp_path / "sweep")
    table = (tmp_path / "sweep" / "report.md").read_text()
    assert "| mock_reach | gac reward | 2 | 1 |" in table  # two runs, one reward
    assert "| mock_reach | gac reward (at step 100) | 1 | 1 |" in table


def test_the_report_follows_a_reward_along_its_run(source, tmp_path) -> None:
    from gac.report import write_report

    for step, seed in ((100, 0), (200, 0), (200, 1)):
        file = reward_snapshot_path(source, step)
        cfg = compose_train(
            [
                *SMOKE,
                "algo=transfer",
                f"algo.source={source}",
                f"algo.reward_file={file}",
                "num_steps=100",
                f"seed={seed}",
            ]  # fmt: skip
        )
        make_workspace(cfg, tmp_path / "sweep" / f"at{step}_s{seed}").train()
    write_report(tmp_path / "sweep")
    text = (tmp_path / "sweep" / "report.md").read_text()
    assert "Reward along its run" in text
    rows = [line for line in text.splitlines() if line.startswith(f"| mock_reach | {source} |")]
    assert [row.split(" | ")[2:4] for row in rows] == [["100", "1"], ["200", "2"]]
    evals = {r["step"]: r["eval/episode_reward"] for r in read_metrics(source / "metrics.jsonl")
             if "eval/episode_reward" in r}  # fmt: skip
    shown = float(rows[1].split(" | ")[4].split(" ± ")[0])  # the source's evaluation at 200
    assert shown == pytest.approx(evals[200], rel=1e-3)
    assert (tmp_path / "sweep" / "reward_along_run_mock_reach.png").is_file()
