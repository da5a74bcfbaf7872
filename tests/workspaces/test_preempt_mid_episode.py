"""Preemption mid-episode: a DMC run stops at the next agent step after the signal, its
checkpoint holds the episode in progress (the env chain's `get_state()`), and the resumed run
continues that episode to the records and final checkpoint of an uninterrupted run, bit for bit.

The signal is raised in-process from the env's `step` at a chosen agent step (the guard turns it
into a request, as a real SIGTERM would); one integration test sends a real SIGTERM to a
`gac-train` process mid-episode and times its exit."""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from gac.envs.dmc import make_env
from gac.run.checkpoint import load_checkpoint, save_checkpoint
from gac.run.preemption import PREEMPTED_EXIT, Preempted
from gac.workspace import make_workspace
from tests.conftest import REPO, SMOKE, compose_train, records, signal_real_run

# cartpole_swingup from states: 1000-step episodes, so a 300-step run never reaches an episode end
CARTPOLE = [
    "env=cartpole_swingup",
    "algo=sac",
    "experiment=smoke",
    "num_steps=300",
    "progress=false",
    "rl.eval_every_steps=300",
    "rl.num_eval_episodes=1",
    "rl.num_final_eval_episodes=1",
]


def assert_same(a: Any, b: Any, path: str = "") -> None:
    """Two checkpoint trees are equal bit for bit (tensors and arrays by value and dtype)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), path
        for key in a:
            assert_same(a[key], b[key], f"{path}.{key}")
    elif isinstance(a, list | tuple):
        assert type(a) is type(b) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, torch.Tensor):
        assert isinstance(b, torch.Tensor) and a.dtype == b.dtype, path
        assert torch.equal(a, b), path
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype, path
        np.testing.assert_array_equal(a, b, err_msg=path)
    else:
        assert a == b, path


def preempt_at(ws, step: int) -> None:
    """Raise SIGTERM from inside the env's step that takes the run from `step` to `step + 1`."""
    env_step = ws.env.step

    def step_then_signal(action):
        if ws.step == step:
            signal.raise_signal(signal.SIGTERM)
        return env_step(action)

    ws.env.step = step_then_signal


def run_preempted(overrides: list[str], run_dir: Path, step: int) -> Preempted:
    ws = make_workspace(compose_train(overrides), run_dir)
    preempt_at(ws, step)
    with pytest.raises(Preempted) as exc:
        ws.train()
    return exc.value


def test_a_mock_env_chain_snapshot_continues_the_episode_exactly(tmp_path: Path) -> None:
    """`get_state` -> checkpoint file (weights_only) -> `set_state` into an env of another seed:
    the next steps, the time limit and the next episode's initial state are the original's."""
    env = make_env("mock", "reach", seed=0)
    env.reset()
    for _ in range(20):
        env.step(np.array([0.3], np.float32))
    save_checkpoint(tmp_path / "s.pt", {"env": env.get_state()})
    other = make_env("mock", "reach", seed=7)
    other.reset()
    other.set_state(load_checkpoint(tmp_path / "s.pt")["env"])
    actions = np.random.default_rng(0).uniform(-1, 1, (40, 1)).astype(np.float32)
    for i, action in enumerate(actions):  # to the time limit at 50, then the next episode
        a, b = env.step(action), other.step(action)
        assert a.step_type == b.step_type and a.reward == b.reward and a.last() == (i == 29)
        np.testing.assert_array_equal(a.observation, b.observation)
        if a.last():
            np.testing.assert_array_equal(env.reset().observation, other.reset().observation)


@pytest.mark.parametrize(
    ("signal_step", "stop_step"),
    [(30, 31), (120, 121), (149, 150)],
    ids=["seed-steps", "learning", "episode-end"],
)
def test_a_preempted_mock_run_stops_at_the_next_step_and_resumes_bit_for_bit(
    tmp_path: Path, signal_step: int, stop_step: int
) -> None:
    """Mid-episode (steps 31 and 121 of 50-step episodes) the run stops one step after the
    signal, not at the episode end; at an episode end (150) the checkpoint holds no episode, as
    the regular ones and those of earlier runs: both resume to the uninterrupted run."""
    full = tmp_path / "full"
    make_workspace(compose_train(SMOKE), full).train()
    run = tmp_path / "run"
    exc = run_preempted(SMOKE, run, signal_step)
    assert exc.step == stop_step and exc.signum == signal.SIGTERM
    state = load_checkpoint(run / "checkpoints" / "latest.pt")  # weights_only=True
    assert state["step"] == stop_step
    assert json.loads((run / "metrics.json").read_text()) == {
        "status": "preempted",
        "step": stop_step,
    }
    if stop_step % 50:
        episode = state["episode_in_progress"]
        assert episode["episode_length"] == stop_step % 50
        assert episode["env"]["t"] == stop_step % 50
        assert episode["time_step"]["observation"].dtype == np.float32
    else:
        assert "episode_in_progress" not in state

    resumed = make_workspace(compose_train(SMOKE), run)
    metrics = resumed.train()
    assert resumed.resumed_from == stop_step and metrics["step"] == 300
    assert records(run) == records(full)
    assert_same(
        load_checkpoint(run / "checkpoints" / "final.pt"),
        load_checkpoint(full / "checkpoints" / "final.pt"),
    )
    assert "episode_in_progress" not in load_checkpoint(run / "checkpoints" / "final.pt")


def test_a_cartpole_run_preempted_twice_mid_episode_equals_the_uninterrupted_one(
    tmp_path: Path,
) -> None:
    """dm_control's physics, task RandomState and time limit survive the checkpoint: a 300-step
    run of a 1000-step episode, preempted at 151 and, resumed, again at 221."""
    full = tmp_path / "full"
    make_workspace(compose_train(CARTPOLE), full).train()
    run = tmp_path / "run"
    assert run_preempted(CARTPOLE, run, 150).step == 151
    episode = load_checkpoint(run / "checkpoints" / "latest.pt")["episode_in_progress"]
    assert episode["env"]["step_count"] == episode["episode_length"] == 151
    assert run_preempted(CARTPOLE, run, 220).step == 221
    metrics = make_workspace(compose_train(CARTPOLE), run).train()
    assert metrics["step"] == 300 and metrics["episode"] == 0  # never reached an episode end
    assert records(run) == records(full)
    assert_same(
        load_checkpoint(run / "checkpoints" / "final.pt"),
        load_checkpoint(full / "checkpoints" / "final.pt"),
    )


@pytest.mark.slow  # renders ~100 frames
def test_a_pixel_env_snapshot_holds_the_frame_stack_and_continues_exactly(tmp_path: Path) -> None:
    """Pixels: the snapshot holds the stacked frames (past frames cannot be rendered again) and
    the physics; the next frames rendered after `set_state` are the original's, bit for bit."""
    kwargs = {"from_pixels": True, "action_repeat": 2, "frame_stack": 3, "image_size": 64}
    env = make_env("cartpole", "swingup", seed=0, **kwargs)
    env.reset()
    actions = np.random.default_rng(0).uniform(-1, 1, (30, 1)).astype(np.float32)
    for action in actions[:10]:
        obs = env.step(action).observation
    state = env.get_state()
    assert state["frames"].shape == (3, 3, 64, 64) and state["frames"].dtype == np.uint8
    np.testing.assert_array_equal(state["frames"].reshape(9, 64, 64), obs)
    save_checkpoint(tmp_path / "s.pt", {"env": state})
    other = make_env("cartpole", "swingup", seed=3, **kwargs)
    other.reset()
    other.set_state(load_checkpoint(tmp_path / "s.pt")["env"])
    for action in actions[10:]:
        np.testing.assert_array_equal(env.step(action).observation, other.step(action).observation)


@pytest.mark.integration
def test_sigterm_mid_episode_exits_within_seconds_and_the_rerun_resumes(
    tmp_path: Path, console_script
) -> None:
    """A real `gac-train` on cartpole (1000-step episodes), SIGTERM after its first logged
    learning steps: it checkpoints at the next step and exits 143 within a few seconds (it used
    to run on to the episode end, minutes on a CPU)."""
    run = tmp_path / "run"
    command = [
        console_script("gac-train"),
        *CARTPOLE[:3],
        "num_steps=100000",
        "progress=false",
        "rl.log_every_steps=5",
        "rl.num_eval_episodes=1",
        "rl.num_final_eval_episodes=1",
        f"hydra.run.dir={run}",
    ]
    proc, sent = signal_real_run(command, run, signal.SIGTERM, past_step=120)  # updating
    _, err = proc.communicate(timeout=120)
    seconds = time.monotonic() - sent
    print(f"SIGTERM to exit: {seconds:.2f} s")
    assert proc.returncode == PREEMPTED_EXIT, err.decode()
    assert seconds < 5.0, f"{seconds:.1f} s from SIGTERM to exit"
    state = load_checkpoint(run / "checkpoints" / "latest.pt")
    step = state["step"]
    assert 120 < step < 1000 and state["episode_in_progress"]["episode_length"] == step
    assert f"checkpoint saved at step {step}" in err.decode()
    assert json.loads((run / "metrics.json").read_text()) == {"status": "preempted", "step": step}
    rerun = subprocess.run(
        [command[0], *command[1:4], f"num_steps={step + 10}", *command[5:]],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert rerun.returncode == 0, rerun.stderr
    assert f"resuming {run} from step {step} of {step + 10}" in rerun.stdout
    assert json.loads((run / "metrics.json").read_text())["step"] == step + 10
