"""The DMC Workspace on the real YAML: SAC solves the mock task, determinism, kill-and-resume,
checkpoint round trip, evaluation, demonstrations, the demonstrations hook, and the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from gac.data.demos import Demonstrations, load_demonstrations
from gac.data.frame_replay import FrameStackReplay
from gac.errors import UserError
from gac.run.checkpoint import load_checkpoint
from gac.run.logging import read_metrics
from gac.workspace import make_workspace
from gac.workspaces.dmc import DMCWorkspace
from tests.conftest import SMOKE, compose_train, eval_returns_by_hand, records

TABLE2 = [
    "ball_in_cup_catch",
    "cartpole_swingup",
    "finger_spin",
    "fish_swim",
    "hopper_stand",
    "walker_stand",
    "walker_walk",
    "cheetah_run",
    "quadruped_run",
]


@pytest.mark.parametrize("name", TABLE2 + [f"{n}_pixels" for n in TABLE2])
def test_every_env_config_composes_with_sac(name: str) -> None:
    cfg = compose_train([f"env={name}", "algo=sac"])
    assert cfg.env.name == name and cfg.env.family == "dmc"
    assert cfg.env.workspace == "gac.workspaces.dmc.DMCWorkspace"
    assert cfg.algo.dmc.hidden_dim == cfg.rl.hidden_dim == 256  # the cpu preset
    assert cfg.env.from_pixels == name.endswith("_pixels")
    if cfg.env.from_pixels:
        assert (cfg.env.action_repeat, cfg.env.frame_stack, cfg.env.image_size) == (2, 3, 84)
    paper = compose_train([f"env={name}", "algo=sac", "rl=paper"])
    assert (paper.algo.dmc.hidden_dim, paper.rl.batch_size, paper.algo.dmc.lr) == (1024, 1024, 1e-4)
    assert (paper.rl.seed_steps, paper.algo.dmc.init_temperature) == (5000, 0.01)  # the authors'


@pytest.mark.integration  # a training run to a return threshold
def test_sac_solves_the_mock_task(tmp_path: Path) -> None:
    """Threshold: eval return >= 45 of a best possible ~49 after 1500 steps; the zero action
    policy gets ~37 (50 E[1 - |g|], g uniform on [-1, 1])."""
    cfg = compose_train(
        SMOKE[:3]
        + [
            "num_steps=1500",
            "progress=false",
            "rl.hidden_dim=64",
            "rl.batch_size=64",
            "rl.seed_steps=200",
            "rl.eval_every_steps=750",
            "rl.num_eval_episodes=5",
            "rl.checkpoint_every_steps=1000",
        ]
    )
    metrics = make_workspace(cfg, tmp_path).train()
    assert metrics["step"] == 1500 and metrics["episode"] == 30
    assert metrics["eval/episode_reward"] >= 45.0, metrics
    first_eval = next(r for r in records(tmp_path) if "eval/episode_reward" in r)
    assert first_eval["step"] == 750


def test_same_seed_same_metrics_and_checkpoint_round_trip(tmp_path: Path) -> None:
    runs = []
    for name in ("a", "b"):
        cfg = compose_train(SMOKE)
        make_workspace(cfg, tmp_path / name).train()
        runs.append(records(tmp_path / name))
    assert runs[0] == runs[1]
    assert any("train/critic_loss" in r for r in runs[0])
    assert [r["step"] for r in runs[0] if "eval/episode_reward" in r] == [100, 200, 300]
    other = _records_of_seed(tmp_path / "c", seed=1)
    assert other != runs[0]

    # final.pt into a fresh workspace gives the same actions
    ws = make_workspace(compose_train(SMOKE), tmp_path / "a")
    state = load_checkpoint(tmp_path / "a" / "checkpoints" / "final.pt")
    assert state["step"] == 300 and "replay" in state and state["replay"]["size"] == 300
    ws.agent.load_state_dict(state["agent"])
    fresh = make_workspace(compose_train(SMOKE), tmp_path / "a")
    assert fresh.load_policy() == 300
    obs = np.array([0.3, -0.5], dtype=np.float32)
    np.testing.assert_array_equal(ws.agent.act(obs, True), fresh.agent.act(obs, True))


def _records_of_seed(run_dir: Path, seed: int) -> list[dict]:
    make_workspace(compose_train(SMOKE + [f"seed={seed}"]), run_dir).train()
    return records(run_dir)


class _Killed(RuntimeError):
    pass


def test_a_killed_run_resumes_where_it_stopped(tmp_path: Path) -> None:
    full = tmp_path / "full"
    make_workspace(compose_train(SMOKE), full).train()

    killed = tmp_path / "killed"
    ws = make_workspace(compose_train(SMOKE), killed)
    update = ws.agent.update

    def update_then_die(batch, step):
        if step == 250:  # after the checkpoint at step 200
            raise _Killed
        return update(batch, step)

    ws.agent.update = update_then_die
    with pytest.raises(_Killed):
        ws.train()
    assert load_checkpoint(killed / "checkpoints" / "latest.pt")["step"] == 200
    assert max(r["step"] for r in read_metrics(killed / "metrics.jsonl")) > 200

    resumed = make_workspace(compose_train(SMOKE), killed)
    metrics = resumed.train()
    assert metrics["step"] == 300
    assert records(killed) == records(full)  # identical to the uninterrupted run
    # resuming a finished run changes nothing (no second final evaluation)
    assert make_workspace(compose_train(SMOKE), killed).train() == metrics
    assert records(killed) == records(full)
    a = load_checkpoint(full / "checkpoints" / "final.pt")["agent"]["actor"]
    b = load_checkpoint(killed / "checkpoints" / "final.pt")["agent"]["actor"]
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=0, atol=0)


def test_resume_without_saved_replay_refills_it(tmp_path: Path) -> None:
    cfg = compose_train(SMOKE + ["rl.save_replay=false", "num_steps=200"])
    make_workspace(cfg, tmp_path).train()
    assert "replay" not in load_checkpoint(tmp_path / "checkpoints" / "latest.pt")
    cfg = compose_train(SMOKE + ["rl.save_replay=false", "num_steps=400"])
    ws = make_workspace(cfg, tmp_path)
    metrics = ws.train()
    assert metrics["step"] == 400
    assert ws.update_start_step == 200 + cfg.rl.seed_steps
    assert len(ws.replay) == 200  # refilled from the resumed step on


def test_evaluate_and_demonstrations(tmp_path: Path) -> None:
    cfg = compose_train(SMOKE)
    make_workspace(cfg, tmp_path).train()
    ws = make_workspace(cfg, tmp_path)
    result = ws.evaluate(num_episodes=3)
    assert result["num_episodes"] == 3 and len(result["returns"]) == 3
    assert result["eval/episode_reward"] == pytest.approx(np.mean(result["returns"]))
    assert result["checkpoint_step"] == 300

    path = ws.make_demonstrations(2, tmp_path / "demos.pt")
    demos = load_demonstrations(path, env_name="mock_reach", obs_shape=(2,), action_dim=1)
    assert demos.num_episodes == 2 and demos.num_transitions == 100
    assert demos.episode_lengths.tolist() == [50, 50]
    torch.testing.assert_close(
        demos.episode_returns.float(), demos.reward.view(2, 50).sum(1), rtol=1e-5, atol=1e-5
    )
    torch.testing.assert_close(demos.discount, torch.ones(100))  # time limits only
    # within an episode next_obs[t] == obs[t + 1] and next_action[t] == action[t + 1]
    torch.testing.assert_close(demos.next_obs[:49], demos.obs[1:50])
    torch.testing.assert_close(demos.next_action[:49], demos.action[1:50])
    # deterministic expert: the action is the policy's mean at obs
    np.testing.assert_allclose(
        ws.agent.act(demos.obs[7].numpy(), eval_mode=True), demos.action[7].numpy(), atol=1e-6
    )


def test_agents_that_ask_receive_demonstrations(tmp_path: Path) -> None:
    expert = tmp_path / "expert"
    make_workspace(compose_train(SMOKE), expert).train()
    demos_path = make_workspace(compose_train(SMOKE), expert).make_demonstrations(
        3, tmp_path / "d.pt"
    )
    cfg = compose_train(SMOKE + [f"demos={demos_path}", "num_demos=2"])
    OmegaConf.set_struct(cfg, False)
    cfg.algo.dmc = {"_target_": "builtins.dict", "obs_shape": "???", "demonstrations": "???"}
    ws = DMCWorkspace(cfg, tmp_path / "imitator")
    assert ws.agent["obs_shape"] == [2]
    assert isinstance(ws.agent["demonstrations"], Demonstrations)
    assert ws.agent["demonstrations"].num_episodes == 2
    del cfg["demos"]
    with pytest.raises(UserError, match="ships none: pass demos="):
        DMCWorkspace(cfg, tmp_path / "imitator2")


@pytest.mark.integration  # a full 1000-step dm_control episode
def test_one_dm_control_episode_end_to_end(tmp_path: Path) -> None:
    cfg = compose_train(
        ["env=cartpole_swingup", "algo=sac", "experiment=smoke", "num_steps=1000"]
        + ["progress=false", "rl.eval_every_steps=1000", "rl.num_eval_episodes=1"]
        + ["rl.num_final_eval_episodes=1"]
    )
    ws = make_workspace(cfg, tmp_path)
    metrics = ws.train()
    assert metrics["episode"] == 1 and metrics["step"] == 1000
    episode = next(r for r in records(tmp_path) if "train/episode_reward" in r)
    assert episode["train/episode_length"] == 1000
    # the logged evaluation is the return of the trained policy, recomputed independently
    (by_hand,) = eval_returns_by_hand(ws, 1000, 1)
    assert metrics["eval/episode_reward"] == pytest.approx(by_hand, rel=1e-9, abs=1e-9)
    logged = [r for r in records(tmp_path) if "eval/episode_reward" in r]
    assert [r["step"] for r in logged] == [1000]
    assert logged[0]["eval/episode_reward"] == metrics["eval/episode_reward"]


def test_cli_train_evaluate_demos(tmp_path: Path, command) -> None:
    """gac-train, gac-evaluate and gac-demos on one run: in this process, and (integration) as
    the installed console scripts."""
    run_dir = tmp_path / "run"
    out = command("gac-train", [*SMOKE, f"hydra.run.dir={run_dir}"], env={"OMP_NUM_THREADS": "1"})
    assert out.returncode == 0, out.stderr
    assert (run_dir / "config.yaml").is_file() and (run_dir / "metrics.csv").is_file()
    assert load_checkpoint(run_dir / "checkpoints" / "final.pt")["step"] == 300
    out = command("gac-evaluate", [f"run={run_dir}", "num_episodes=2"])
    assert out.returncode == 0, out.stderr
    result = json.loads((run_dir / "evaluation.json").read_text())
    assert result["num_episodes"] == 2 and '"eval/episode_reward"' in out.stdout
    out = command("gac-demos", [f"run={run_dir}", "num_episodes=2"])
    assert out.returncode == 0, out.stderr
    assert load_demonstrations(run_dir / "demos.pt", env_name="mock_reach").num_episodes == 2


@pytest.mark.slow
def test_pixels_end_to_end(tmp_path: Path) -> None:
    """One 500-step pixel episode of SAC (encoder, uint8 replay), evaluation and demos."""
    cfg = compose_train(
        ["env=cartpole_swingup_pixels", "algo=sac", "experiment=smoke", "num_steps=500"]
        + ["progress=false", "rl.seed_steps=450", "rl.batch_size=8"]
        + ["rl.eval_every_steps=500", "rl.num_eval_episodes=1", "rl.num_final_eval_episodes=1"]
    )
    ws = make_workspace(cfg, tmp_path)
    assert isinstance(ws.replay, FrameStackReplay) and ws.obs_shape == (9, 84, 84)
    metrics = ws.train()
    assert metrics["episode"] == 1
    (by_hand,) = eval_returns_by_hand(ws, 500, 1)
    assert metrics["eval/episode_reward"] == pytest.approx(by_hand, rel=1e-9, abs=1e-9)
    replay = load_checkpoint(tmp_path / "checkpoints" / "final.pt")["replay"]
    assert replay["frames"].dtype == np.uint8 and replay["frames"].shape[1:] == (3, 84, 84)
    demos = load_demonstrations(ws.make_demonstrations(1, tmp_path / "demos.pt"))
    assert demos.obs.shape == (500, 9, 84, 84) and demos.obs.dtype == torch.uint8


@pytest.mark.integration  # renders and encodes video (ffmpeg)
def test_evaluation_video_has_the_frames_and_size_asked_for(tmp_path: Path, cli) -> None:
    import imageio.v2 as imageio
    from PIL import Image

    cfg = compose_train(
        ["env=cartpole_swingup", "algo=sac", "experiment=smoke", "num_steps=20", "rl.seed_steps=20"]
        + ["rl.eval_every_steps=20", "rl.num_eval_episodes=1", "rl.num_final_eval_episodes=1"]
    )
    make_workspace(cfg, tmp_path).train()
    out = cli(
        "gac-evaluate", [f"run={tmp_path}", "num_episodes=1", "video=true", "video_frames=24"]
    )
    assert out.returncode == 0, out.stderr
    video = json.loads((tmp_path / "evaluation.json").read_text())["video"]
    mp4, gif = Path(video["mp4"]), Path(video["gif"])
    assert mp4.name == f"video_return{np.mean(video['returns']):.0f}.mp4" and video["frames"] == 24
    frames = imageio.mimread(mp4)
    assert len(frames) == 24 and frames[0].shape == (240, 240, 3)
    with Image.open(gif) as im:
        assert im.n_frames == 6 and im.size == (120, 120)
