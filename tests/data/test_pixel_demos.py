"""Pixel demonstrations from a state expert (gac.data.pixel_demos, `gac-demos pixels=true`): the
recorded episodes are the state expert's own, step by step; the pixels are those episodes'
frames under the pixel protocol; the file loads as the pixel env's demonstrations; the CLI's
mistakes are one line each. Episodes are cut to a few agent steps (about 40 frames/s here)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
import torch

from gac.commands.cli import load_run
from gac.data.demos import load_demonstrations, save_demonstrations
from gac.data.pixel_demos import (
    PixelProtocol,
    make_pixel_demonstrations,
    pixel_protocol,
)
from gac.envs.dmc import make_env
from gac.errors import UserError
from gac.experts import load_expert_policy
from gac.workspace import make_workspace
from gac.workspaces.demonstration_files import DEMO_SEED_OFFSET
from tests.conftest import CONF_DIR, compose_train

ENV, SEED, NUM_EPISODES, MAX_STEPS = "cartpole_swingup", 7, 2, 12


@pytest.fixture(scope="module")
def protocol() -> PixelProtocol:
    return pixel_protocol(ENV, CONF_DIR)


@pytest.fixture(scope="module")
def expert():
    torch.set_num_threads(1)
    return load_expert_policy(ENV)


@pytest.fixture(scope="module")
def demos(protocol, expert):
    return make_pixel_demonstrations(
        expert.act, protocol, NUM_EPISODES, SEED, {"state_env": ENV}, max_steps=MAX_STEPS
    )


def _episodes(demos, key: str) -> list[torch.Tensor]:
    return list(getattr(demos, key).split(demos.episode_lengths.tolist()))


def test_the_protocol_is_read_from_the_pixel_config(protocol) -> None:
    assert protocol == PixelProtocol("cartpole_swingup_pixels", "cartpole", "swingup", 84, 3, 2)
    assert protocol.obs_shape == (9, 84, 84)


def test_pixel_episodes_line_up_with_the_state_expert_step_by_step(demos, protocol, expert):
    """The same expert, seed and action repeat in the *state* env takes the same actions and
    gets the same rewards; replaying those actions in a fresh pixel env gives the same frames."""
    state_env = make_env("cartpole", "swingup", seed=SEED, action_repeat=protocol.action_repeat)
    pixel_env = protocol.make_env(SEED)
    keys = ("action", "reward", "next_action", "obs", "next_obs")
    for action, reward, next_action, obs, next_obs in zip(
        *(_episodes(demos, k) for k in keys), strict=True
    ):
        time_step, pixel_step = state_env.reset(), pixel_env.reset()
        np.testing.assert_array_equal(pixel_step.observation, obs[0].numpy())
        for t in range(MAX_STEPS):
            a = expert.act(time_step.observation)
            np.testing.assert_array_equal(a, action[t].numpy())
            time_step = state_env.step(a)
            assert float(reward[t]) == np.float32(time_step.reward)
            pixel_step = pixel_env.step(action[t].numpy())
            np.testing.assert_array_equal(pixel_step.observation, next_obs[t].numpy())
        # next_action at the cut is the expert's action at the state it reached
        np.testing.assert_array_equal(next_action[-1].numpy(), expert.act(time_step.observation))
    assert demos.reward.abs().sum() > 0  # a real episode, not zeros


def test_pixel_observations_follow_the_protocol(demos, protocol) -> None:
    n, k = NUM_EPISODES * MAX_STEPS, protocol.frame_stack
    assert demos.obs.dtype == demos.next_obs.dtype == torch.uint8
    assert tuple(demos.obs.shape) == (n, *protocol.obs_shape) == tuple(demos.next_obs.shape)
    assert demos.episode_lengths.tolist() == [MAX_STEPS] * NUM_EPISODES
    assert (demos.discount == 1).all()  # a cut (or time limit) is not a terminal
    for obs, next_obs, action, next_action in zip(
        *(_episodes(demos, key) for key in ("obs", "next_obs", "action", "next_action")),
        strict=True,
    ):
        assert torch.equal(next_obs[:-1], obs[1:])  # x_{t+1} is the next step's x
        assert torch.equal(next_action[:-1], action[1:])
        frames = obs[0].reshape(k, 3, *obs.shape[2:])
        assert all(torch.equal(frames[i], frames[0]) for i in range(k))  # first frame x K
        assert torch.equal(obs[1:, :-3], obs[:-1, 3:])  # the stack slides one frame per step
        assert frames[0].float().std() > 10  # a rendered image, not a blank
    # the two episodes start from different initial states (the env's RandomState goes on)
    starts = [obs[0] for obs in _episodes(demos, "obs")]
    assert not torch.equal(starts[0], starts[1])


def test_the_file_loads_as_pixel_demonstrations(demos, protocol, tmp_path) -> None:
    path = save_demonstrations(tmp_path / "pixels.pt", demos)
    loaded = load_demonstrations(
        path, env_name="cartpole_swingup_pixels", obs_shape=protocol.obs_shape, action_dim=1
    )
    assert torch.equal(loaded.obs, demos.obs) and torch.equal(loaded.action, demos.action)
    sums = [float(r.double().sum()) for r in _episodes(loaded, "reward")]
    np.testing.assert_allclose(loaded.episode_returns.numpy(), sums, rtol=1e-6)
    assert loaded.metadata == {
        "from_pixels": True,
        "action_repeat": 2,
        "frame_stack": 3,
        "image_size": 84,
        "seed": SEED,
        "max_steps": MAX_STEPS,
        "state_env": ENV,
    }


def test_a_task_without_pixel_config_is_a_user_error() -> None:
    with pytest.raises(UserError, match="no pixel config for 'cheetah_run_slippery'"):
        pixel_protocol("cheetah_run_slippery", CONF_DIR)


# ----- gac-demos pixels=true ------------------------------------------------------------------
def _run_dir(tmp_path: Path, env: str, checkpoint: bool = False) -> Path:
    """A run directory of `env` with its config.yaml (and an untrained final.pt): no training."""
    run = tmp_path / env
    algo = [] if env == "gridworld" else ["algo=sac"]
    ws = make_workspace(compose_train([f"env={env}", *algo, "experiment=smoke"]), run)
    ws.prepare()
    if checkpoint:
        ws.save_final()
    return run


def test_cli_writes_pixel_demos_of_the_shipped_expert(tmp_path, cli) -> None:
    out = tmp_path / "expert.pt"
    args = [f"expert={ENV}", "pixels=true", "num_episodes=1", "max_steps=3", f"out={out}"]
    code, stdout, stderr = cli("gac-demos", args)
    assert code == 0, stderr
    demos = load_demonstrations(out, env_name="cartpole_swingup_pixels", obs_shape=(9, 84, 84))
    ret = float(demos.episode_returns[0])
    assert (
        stdout.strip() == f"wrote {out}: 1 episodes, returns mean {ret:.1f} ({ret:.1f}, {ret:.1f})"
    )
    assert demos.metadata["seed"] == DEMO_SEED_OFFSET  # the shipped expert's seed 0 + offset
    assert demos.metadata["source"].endswith("gac/experts/cartpole_swingup/actor.pt")
    assert demos.metadata["state_env"] == ENV and demos.num_transitions == 3


def test_cli_writes_pixel_demos_of_a_state_run(tmp_path, cli) -> None:
    run = _run_dir(tmp_path, ENV, checkpoint=True)
    args = [f"run={run}", "pixels=true", "num_episodes=1", "max_steps=2"]
    code, _, stderr = cli("gac-demos", args)
    assert code == 0, stderr
    demos = load_demonstrations(run / "demos_pixels.pt", env_name="cartpole_swingup_pixels")
    ws = load_run(run)
    ws.load_policy()
    seed = int(ws.cfg.seed) + DEMO_SEED_OFFSET
    first = make_env("cartpole", "swingup", seed=seed, action_repeat=2).reset().observation
    np.testing.assert_array_equal(demos.action[0].numpy(), ws.agent.act(first, eval_mode=True))
    assert demos.metadata["source"] == str(run) and demos.metadata["seed"] == seed
    assert demos.metadata["checkpoint_step"] == 0 and demos.metadata["state_env"] == ENV


@pytest.mark.parametrize(
    "args, message",
    [
        (["pixels=true"], "pixels=true takes run=<state expert run dir> or expert=<env name>"),
        (["run=x", f"expert={ENV}", "pixels=true"], "not both"),
        (["expert=fish_swim", "pixels=true"], "no shipped expert for 'fish_swim'"),
        ([f"expert={ENV}"], "expert= takes pixels=true"),
        (["expert=x", "pixels=maybe"], "pixels must be true or false"),
        ([f"expert={ENV}", "pixels=true", "ship=true"], "does not take pixels=true"),
        (["run=/no/such/run", "pixels=true"], "is not a gac run directory"),
    ],
)
def test_cli_mistakes_are_one_line(args, message, cli) -> None:
    code, stdout, stderr = cli("gac-demos", args)
    assert code == 2 and stdout == ""
    assert stderr.count("\n") == 1 and stderr.startswith("error: ") and message in stderr


@pytest.mark.parametrize(
    "env, message",
    [
        ("mock_reach", "no pixel config for 'mock_reach'"),
        ("cartpole_swingup_pixels", "takes a DMC state run; {run} is a pixel run"),
        ("gridworld", "takes a DMC state run; {run} is a tabular run"),
    ],
)
def test_cli_refuses_runs_that_are_not_dmc_state_runs(env, message, tmp_path, cli) -> None:
    run = _run_dir(tmp_path, env)
    code, _, stderr = cli("gac-demos", [f"run={run}", "pixels=true"])
    assert code == 2 and stderr.startswith("error: ") and message.format(run=run) in stderr
    assert not (run / "demos_pixels.pt").exists()


@pytest.mark.integration  # the installed script: nothing else on stderr (no import-time noise)
def test_the_console_script_reports_a_mistake_in_one_line(console_script) -> None:
    out = subprocess.run(
        [console_script("gac-demos"), "expert=fish_swim", "pixels=true"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert out.stderr.strip().splitlines() == [
        "error: no shipped expert for 'fish_swim'; shipped: "
        "ball_in_cup_catch, cartpole_swingup, cheetah_run, walker_walk"
    ]
