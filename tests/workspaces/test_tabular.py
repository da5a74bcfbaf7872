"""The main job (gac-train on the gridworld) through the real configs, resume and CLI errors."""

import json
import subprocess

import numpy as np
import pytest

from gac.checkpoint import load_checkpoint
from gac.logging import read_metrics
from gac.workspace import NotAvailableError, make_workspace
from tests.conftest import REPO, compose_train


def run(tmp_path, overrides):
    cfg = compose_train(overrides)
    return make_workspace(cfg, tmp_path).train()


def test_main_job_recovers_the_reward(tmp_path):
    final = run(tmp_path, ["progress=false"])
    # 100 sampled trajectories: reported, and small on this problem
    assert final["eval/reward_mse"] < 0.01
    assert (
        final["eval/counterfactual_max_abs_log_error"]
        < final["eval/counterfactual_no_update_log_error"] / 5
    )
    records = read_metrics(tmp_path / "metrics.jsonl")
    assert records[-1]["step"] == 300 and "train/log_likelihood" in records[-1]
    assert json.loads((tmp_path / "metrics.json").read_text())["step"] == 300
    assert (tmp_path / "metrics.csv").read_text().startswith("step,")
    assert load_checkpoint(tmp_path / "checkpoints" / "latest.pt")["step"] == 300


def test_same_seed_same_metrics_and_resume_continues(tmp_path):
    fresh = run(tmp_path / "fresh", ["progress=false", "num_steps=60"])
    again = run(tmp_path / "again", ["progress=false", "num_steps=60"])
    assert fresh == again
    # a run stopped at step 30 then restarted in the same dir ends where the fresh one does
    run(tmp_path / "resumed", ["progress=false", "num_steps=30", "env.checkpoint_every_steps=10"])
    resumed = run(tmp_path / "resumed", ["progress=false", "num_steps=60"])
    assert resumed == fresh  # bit-identical
    steps = [r["step"] for r in read_metrics(tmp_path / "resumed" / "metrics.jsonl")]
    assert steps == sorted(set(steps))  # no duplicated records


def test_exact_expert_reaches_machine_precision(tmp_path):
    """With exact expert occupancies instead of samples the MSE is below 1e-8."""
    import gac.tabular as gt
    from gac.envs.gridworld import make_gridworld

    world = make_gridworld()
    expert = gt.soft_policy(gt.soft_q(world.mdp, world.reward, world.theta_true))
    result = gt.fit_maxent_irl(world.mdp, world.reward, expert, np.zeros(4), 300, lr=0.1)
    states, actions = np.indices((64, 5)).reshape(2, -1)
    mse = gt.reward_mse_after_shift(
        world.reward.values(world.theta_true), world.reward.values(result.theta), states, actions
    )
    assert mse < 1e-8


def test_learned_score_is_refused_on_tabular_envs(tmp_path):
    with pytest.raises(NotAvailableError, match="score=exact"):
        make_workspace(compose_train(["score=learned"]), tmp_path)


def test_gac_train_console_script(tmp_path, console_script):
    out = subprocess.run(
        [console_script("gac-train"), "experiment=smoke", f"hydra.run.dir={tmp_path}"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "config.yaml").exists() and (tmp_path / "metrics.json").exists()
    assert "eval/reward_mse" in out.stdout


def test_unknown_config_name_lists_the_options(tmp_path, console_script):
    out = subprocess.run(
        [console_script("gac-train"), "env=no_such_env", f"hydra.run.dir={tmp_path}"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
    )
    assert out.returncode != 0
    assert "no_such_env" in out.stderr and "gridworld" in out.stderr


def test_evaluate_is_not_available_for_tabular_runs(tmp_path, console_script):
    run(tmp_path, ["progress=false", "num_steps=10"])
    (tmp_path / "config.yaml").write_text(
        __import__("omegaconf").OmegaConf.to_yaml(compose_train(["num_steps=10"]), resolve=True)
    )
    out = subprocess.run(
        [console_script("gac-evaluate"), f"run={tmp_path}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode != 0 and "not available" in out.stderr


def test_wandb_logger_runs_offline_beside_the_plain_files(tmp_path, monkeypatch):
    monkeypatch.delenv("WANDB_MODE", raising=False)  # the config's default (offline) must hold
    final = run(tmp_path, ["progress=false", "num_steps=10", "logger=wandb"])
    assert final["step"] == 10
    assert list((tmp_path / "wandb").glob("offline-run-*")), "no offline wandb run written"
    assert read_metrics(tmp_path / "metrics.jsonl")[-1]["step"] == 10


def test_num_threads_sets_torch_threads(tmp_path):
    import torch

    before = torch.get_num_threads()
    try:
        # the test suite runs with one thread (tests/conftest.py), so ask for two
        make_workspace(compose_train(["num_threads=2"]), tmp_path)
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)
