"""Run integrity: a run directory belongs to one config, run directories never collide,
divergence stops a run without touching its last good checkpoint, user errors are one line,
KW resumes bit-identically, orphaned .tmp files go, wandb resumes the same run."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
import torch

from gac.errors import ConfigMismatchError, DivergenceError
from gac.run.checkpoint import load_checkpoint
from gac.run.guard import first_non_finite
from gac.run.logging import read_metrics
from gac.workspace import config_differences, make_workspace, wandb_run_id
from tests.conftest import KW, KW_SCIPY, SMOKE, compose_train, one_error_line

GRID = ["progress=false", "num_steps=20", "env.log_every_steps=10", "env.checkpoint_every_steps=10"]


def _snapshot(run_dir: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(run_dir)): p.read_bytes()
        for p in sorted(run_dir.rglob("*"))
        if p.is_file()
    }


# ----- 1. one config per run directory ------------------------------------------------------
def test_config_differences_ignores_only_the_resumable_keys() -> None:
    saved = {
        "seed": 0,
        "num_steps": 10,
        "progress": True,
        "logger": {"wandb": False},
        "a": {"b": 1},
    }
    same = {"seed": 0, "num_steps": 99, "progress": False, "logger": {"wandb": True}, "a": {"b": 1}}
    assert config_differences(saved, same) == []
    other = {**same, "seed": 1, "a": {"b": 2, "c": 3}}
    assert config_differences(saved, other) == ["a.b", "a.c", "seed"]


def test_an_option_added_since_a_run_began_at_its_old_behaviour_is_no_difference() -> None:
    """A run checkpointed before demo_selection / past_learner_weight existed resumes when they
    are at the values that reproduce how it ran, and not at others (gac.workspace.ADDED_OPTIONS)."""
    saved = {"seed": 0, "algo": {"dmc": {"lr": 1}}}
    same = {
        **saved,
        "demo_selection": "first",
        "algo": {"dmc": {"lr": 1, "past_learner_weight": 0.0}},
    }
    assert config_differences(saved, same) == []
    other = {
        **same,
        "demo_selection": "random",
        "algo": {"dmc": {"lr": 1, "past_learner_weight": 1.0}},
    }
    assert config_differences(saved, other) == ["algo.dmc.past_learner_weight", "demo_selection"]


def test_a_run_recorded_with_a_path_into_gac_experts_resumes_under_its_portable_name() -> None:
    """Runs made before `demos: expert:<env>` recorded this machine's path (issue 41, item 4)."""
    saved = {"seed": 0, "demos": "/old/machine/gac/experts/walker_walk/demos_10.pt"}
    assert config_differences(saved, {"seed": 0, "demos": "expert:walker_walk"}) == []
    assert config_differences(saved, {"seed": 0, "demos": "expert:cartpole_swingup"}) == ["demos"]


def test_a_run_recorded_with_the_old_dmc_workspace_path_resumes_and_loads() -> None:
    """gac.workspaces.rl was renamed gac.workspaces.dmc (issue 41): older run configs name the
    old path; they resume, and make_workspace builds the class where it is now."""
    from gac.workspace import LEGACY_WORKSPACES

    saved = {"env": {"workspace": "gac.workspaces.rl.DMCWorkspace"}}
    assert (
        config_differences(saved, {"env": {"workspace": "gac.workspaces.dmc.DMCWorkspace"}}) == []
    )
    from hydra.utils import get_class

    from gac.workspaces.dmc import DMCWorkspace

    assert get_class(LEGACY_WORKSPACES["gac.workspaces.rl.DMCWorkspace"]) is DMCWorkspace


def test_gac_options_saved_under_rl_gac_resume_under_algo_dmc() -> None:
    """Configs saved before GAC's options moved to algo.dmc (issue 41, item 1): rl.gac.* echoed
    them, and the freeze step was algo.dmc.reward_update_until_step."""
    saved = {
        "num_steps": 300_000,
        "rl": {"gac": {"reward_lr": 1e-4, "reward_update_until": 0.7}},
        "algo": {"dmc": {"reward_lr": 1e-4, "reward_update_until_step": 210_000}},
    }
    now = {"num_steps": 300_000, "algo": {"dmc": {"reward_lr": 1e-4, "reward_update_until": 0.7}}}
    assert config_differences(saved, now) == []
    later = {"num_steps": 300_000, "algo": {"dmc": {"reward_lr": 1e-4, "reward_update_until": 0.5}}}
    assert config_differences(saved, later) == ["algo.dmc.reward_update_until"]


def test_config_differences_ignore_the_algorithms_sections_for_other_families() -> None:
    """A DMC run reads algo.dmc, not algo.kw or algo.tabular: those may change on resume."""
    saved = {"env": {"family": "dmc"}, "algo": {"dmc": {"lr": 1}, "kw": {"hidden_dim": 256}}}
    later = {"env": {"family": "dmc"}, "algo": {"dmc": {"lr": 1}, "kw": {"hidden_dim": 64}}}
    assert config_differences(saved, later) == []
    changed = {**later, "algo": {**later["algo"], "dmc": {"lr": 2}}}
    assert config_differences(saved, changed) == ["algo.dmc.lr"]
    as_kw = {"env": {"family": "kw"}, "algo": later["algo"]}
    assert config_differences({**saved, "env": {"family": "kw"}}, as_kw) == ["algo.kw.hidden_dim"]


def test_resume_with_another_config_is_refused_and_nothing_is_written(tmp_path, capsys) -> None:
    run = tmp_path / "run"
    make_workspace(compose_train(GRID), run).train()
    before = _snapshot(run)
    for change in (["seed=3"], ["algo.tabular.lr=0.5"], ["algo=mle"]):
        with pytest.raises(ConfigMismatchError, match=change[0].split("=")[0].split(".")[-1]):
            make_workspace(compose_train(GRID + change), run).train()
        assert _snapshot(run) == before  # config.yaml, metrics, checkpoints untouched
    with pytest.raises(ConfigMismatchError, match="can only be extended"):
        make_workspace(compose_train(GRID[:1] + ["num_steps=10"] + GRID[2:]), run).train()
    # a legitimate resume (a larger budget) says so and continues
    capsys.readouterr()
    final = make_workspace(compose_train(GRID[:1] + ["num_steps=30"] + GRID[2:]), run).train()
    assert f"resuming {run} from step 20 of 30" in capsys.readouterr().out
    assert final["step"] == 30 and final["status"] == "finished"
    assert load_checkpoint(run / "checkpoints" / "latest.pt")["config"]["num_steps"] == 30


def test_cli_refuses_a_run_dir_of_another_config_in_one_line(tmp_path, cli) -> None:
    run = tmp_path / "run"
    ok = cli("gac-train", [*GRID, f"hydra.run.dir={run}"])
    assert ok.returncode == 0, ok.stderr

    def snapshot() -> dict[str, bytes]:  # Hydra's job log (cli.log) only ever appends
        return {k: v for k, v in _snapshot(run).items() if k != "cli.log"}

    before = snapshot()
    out = cli("gac-train", [*GRID, "seed=3", f"hydra.run.dir={run}"])
    line = one_error_line(out)
    assert "seed (0 -> 3)" in line and "another config" in line
    assert snapshot() == before  # .hydra/ and config.yaml untouched as well
    # gac-evaluate still works on that run (its config.yaml was not overwritten)
    assert "seed: 0" in (run / "config.yaml").read_text()


# ----- 2. unique run directories ------------------------------------------------------------
@pytest.mark.integration  # two processes at once
def test_runs_started_in_the_same_second_get_their_own_directories(tmp_path, console_script):
    procs = [
        subprocess.Popen(
            [console_script("gac-train"), "progress=false", "num_steps=5"],
            cwd=tmp_path,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        for _ in range(2)
    ]
    for p in procs:
        assert p.wait(timeout=300) == 0, p.stderr.read()
    runs = sorted((tmp_path / "outputs" / "gridworld" / "gac").iterdir())
    assert len(runs) == 2
    for run in runs:
        assert [r["step"] for r in read_metrics(run / "metrics.jsonl")] == [5]
        # <date>_<time>_<6 hex>: readable and unique
        assert len(run.name.split("_")) == 3 and len(run.name.split("_")[-1]) == 6


# ----- 3. divergence ------------------------------------------------------------------------
def test_first_non_finite_finds_the_path() -> None:
    state = {"agent": {"w": torch.ones(3), "opt": [np.ones(2), np.array([1.0, np.nan])]}}
    assert first_non_finite(state) == ("agent.opt[1]", "nan")
    assert first_non_finite({"replay": np.array([np.inf]), "x": 1.0}) is None  # data not scanned
    assert first_non_finite({"loss": float("-inf")}) == ("loss", float("-inf"))


def test_tabular_divergence_stops_the_run_and_says_where(tmp_path, cli) -> None:
    run = tmp_path / "run"
    out = cli("gac-train", ["algo.tabular.lr=1e300", "num_steps=30", "progress=false",
                            f"hydra.run.dir={run}"])  # fmt: skip
    line = one_error_line(out, code=3)
    assert "diverged at step 10" in line and "eval/reward_mse" in line
    final = json.loads((run / "metrics.json").read_text())
    assert final["status"] == "diverged" and final["diverged_step"] == 10
    assert not (run / "checkpoints" / "latest.pt").exists()  # nothing non-finite saved


def test_kw_divergence_stops_the_run(tmp_path) -> None:
    ws = make_workspace(compose_train([*KW, "num_steps=30", "algo.kw.lr=1e6"]), tmp_path)
    with pytest.raises(DivergenceError) as exc:
        ws.train()
    assert json.loads((tmp_path / "metrics.json").read_text())["status"] == "diverged"
    assert exc.value.step <= 30


def test_dmc_divergence_keeps_the_last_good_checkpoint(tmp_path) -> None:
    ws = make_workspace(compose_train(SMOKE), tmp_path)
    update = ws.agent.update

    def poison_after_checkpoint(batch, step):
        if step == 230:  # after the checkpoint at step 200: the actor's weights become NaN
            with torch.no_grad():
                next(ws.agent.actor.parameters()).fill_(float("nan"))
        return update(batch, step)

    ws.agent.update = poison_after_checkpoint
    with pytest.raises(DivergenceError) as exc:
        ws.train()
    assert exc.value.step > 200
    latest = load_checkpoint(tmp_path / "checkpoints" / "latest.pt")
    assert latest["step"] == 200 and first_non_finite(latest) is None
    assert not (tmp_path / "checkpoints" / "final.pt").exists()
    final = json.loads((tmp_path / "metrics.json").read_text())
    assert final["status"] == "diverged" and final["diverged_step"] == exc.value.step
    assert all(v is not None for r in read_metrics(tmp_path / "metrics.jsonl") for v in r.values())


# ----- 5. one-line user errors --------------------------------------------------------------
@pytest.mark.parametrize(
    "args, message",
    [
        (["num_steps=-5"], "num_steps must be a positive integer; got -5"),
        (["num_steps=abc"], "num_steps must be a positive integer; got 'abc'"),
        (["env=mock_reach", "algo=sac", "demos=x.pt"], "demos= is not used by algo=sac"),
        (["env=mock_reach", "algo=dac", "demos=/no/such.pt"], "/no/such.pt"),
        (["env=mock_reach", "algo=dac"], "needs demonstrations and env 'mock_reach' ships none"),
        (["env=cartpole_swingup", "algo=gac", "score=exact"], "needs score=learned"),
        (["env=kw_edu", "env.table=/no/table.csv"], "parameter table not found"),
    ],
)
def test_gac_train_user_errors_are_one_line(tmp_path, cli, args, message) -> None:
    out = cli("gac-train", [*args, "progress=false", f"hydra.run.dir={tmp_path / 'r'}"])
    assert message in one_error_line(out)
    assert not (tmp_path / "r" / "config.yaml").exists()


def test_gac_debug_shows_the_traceback(tmp_path, cli) -> None:
    out = cli("gac-train", ["num_steps=-5", f"hydra.run.dir={tmp_path}"], env={"GAC_DEBUG": "1"})
    assert out.returncode != 0 and "Traceback" in out.stderr


@pytest.mark.parametrize("script, args", [("gac-evaluate", []), ("gac-demos", ["out=x.pt"])])
def test_run_commands_refuse_unknown_arguments(tmp_path, cli, script, args) -> None:
    out = cli(script, [f"run={tmp_path}", *args, "num_episods=3"])
    assert "unknown argument(s) num_episods" in one_error_line(out)
    out = cli(script, [f"run={tmp_path}", *args])
    assert "not a gac run directory" in one_error_line(out)


def test_gac_transfer_passes_other_arguments_to_gac_train(tmp_path, cli) -> None:
    """gac-transfer's own keys are run, env, num_steps, seed, mode; the rest are gac-train
    overrides, which Hydra checks (after the source: tests/workspaces/test_transfer.py)."""
    out = cli("gac-transfer", [f"run={tmp_path}", "env=mock_reach", "x=1"])
    assert "not a gac run directory" in one_error_line(out)


# ----- 7. one resume path: KW bit-identical, .tmp cleanup, wandb id --------------------------
def test_kw_resume_is_bit_identical_with_no_duplicated_records(tmp_path) -> None:
    full = make_workspace(compose_train([*KW, "num_steps=6"]), tmp_path / "full").train()
    part = tmp_path / "part"
    make_workspace(compose_train([*KW, "num_steps=4"]), part).train()
    resumed = make_workspace(compose_train([*KW, "num_steps=6"]), part).train()
    assert resumed == full  # bit-identical, not approx
    steps = [r["step"] for r in read_metrics(part / "metrics.jsonl")]
    assert steps == [0, 1, 2, 3, 4, 5, 6]
    assert steps == [r["step"] for r in read_metrics(tmp_path / "full" / "metrics.jsonl")]


@pytest.mark.parametrize("name", sorted(KW_SCIPY))
def test_a_finished_lbfgs_or_msm_run_rerun_changes_nothing_and_extends(tmp_path, name) -> None:
    """L-BFGS and MSM restart their optimizer on resume, so a finished run must not resume
    one: rerun with the same budget it runs no step; with a larger one it continues."""
    algo = KW_SCIPY[name]
    cfg = compose_train([*KW, "num_steps=9", *algo])
    first = make_workspace(cfg, tmp_path).train()
    theta = (tmp_path / "theta.json").read_text()
    again = make_workspace(cfg, tmp_path).train()
    assert again == first and (tmp_path / "theta.json").read_text() == theta
    assert [r["step"] for r in read_metrics(tmp_path / "metrics.jsonl")][-1] == first["step"]
    longer = make_workspace(compose_train([*KW, "num_steps=12", *algo]), tmp_path).train()
    steps = [r["step"] for r in read_metrics(tmp_path / "metrics.jsonl")]
    assert steps == sorted(set(steps)) and first["step"] < longer["step"] <= 12


def test_orphaned_tmp_files_are_removed_on_start(tmp_path) -> None:
    orphan = tmp_path / "checkpoints" / ".latest.pt.abc123.tmp"
    orphan.parent.mkdir(parents=True)
    orphan.write_bytes(b"half a checkpoint")
    make_workspace(compose_train(GRID), tmp_path).train()
    assert not orphan.exists() and (tmp_path / "checkpoints" / "latest.pt").exists()


@pytest.mark.integration  # wandb
def test_wandb_resume_continues_the_same_run(tmp_path) -> None:
    assert wandb_run_id(tmp_path) == wandb_run_id(tmp_path / ".")
    assert wandb_run_id(tmp_path / "a") != wandb_run_id(tmp_path / "b")
    ws = make_workspace(compose_train([*GRID, "logger=wandb"]), tmp_path)
    ws.train()
    ws2 = make_workspace(
        compose_train([*GRID[:1], "num_steps=30", *GRID[2:], "logger=wandb"]), tmp_path
    )
    ws2.train()
    runs = sorted((tmp_path / "wandb").glob("offline-run-*"))
    # wandb names a run's directory offline-run-<time>-<id>, adding -<n> when a directory of
    # the same second already exists (both halves of a fast resume land in one second)
    same_run = re.compile(rf"offline-run-\d{{8}}_\d{{6}}-{wandb_run_id(tmp_path)}(-\d+)?")
    assert runs and all(same_run.fullmatch(r.name) for r in runs), [r.name for r in runs]


@pytest.mark.parametrize("algo", ["sac", "gac"])
def test_a_run_from_before_learn_temperature_resumes_under_every_algorithm(algo: str) -> None:
    """The SAC learner's options sit at algo.dmc (algo=sac) or algo.dmc.sac (the IRL methods):
    a run saved before rl.learn_temperature existed resumes under either, and a fixed
    temperature does not."""
    from omegaconf import OmegaConf

    now = OmegaConf.to_container(compose_train([f"algo={algo}", "env=cheetah_run"]), resolve=True)
    saved = OmegaConf.to_container(compose_train([f"algo={algo}", "env=cheetah_run"]), resolve=True)
    saved["rl"].pop("learn_temperature")
    learner = saved["algo"]["dmc"] if algo == "sac" else saved["algo"]["dmc"]["sac"]
    learner.pop("learn_temperature")
    assert config_differences(saved, now) == []
    fixed = OmegaConf.to_container(
        compose_train([f"algo={algo}", "env=cheetah_run", "rl.learn_temperature=false"]),
        resolve=True,
    )
    assert "rl.learn_temperature" in config_differences(saved, fixed)
