"""DMC envs: specs and shapes from states (all Table 2 tasks), one pixel test, wrappers, seeding."""

from __future__ import annotations

import dm_env
import numpy as np
import pytest
from dm_env import specs

from gac.envs import wrappers
from gac.envs.dmc import action_dim, make_env, obs_shape, random_state
from gac.envs.mock import ReachEnv

# (domain, task, flattened state dimension, action dimension), from the dm_control specs.
TABLE2_TASKS = [
    ("ball_in_cup", "catch", 8, 2),
    ("cartpole", "swingup", 5, 1),
    ("finger", "spin", 9, 2),
    ("fish", "swim", 24, 5),
    ("hopper", "stand", 15, 4),
    ("walker", "stand", 24, 6),
    ("walker", "walk", 24, 6),
    ("cheetah", "run", 17, 6),
    ("quadruped", "run", 78, 12),
]


@pytest.mark.parametrize("domain,task,dim,num_actions", TABLE2_TASKS)
def test_state_specs_and_shapes(domain: str, task: str, dim: int, num_actions: int) -> None:
    env = make_env(domain, task, seed=0)
    assert obs_shape(env) == (dim,)
    assert action_dim(env) == num_actions
    time_step = env.reset()
    assert time_step.first()
    assert time_step.observation.shape == (dim,)
    assert time_step.observation.dtype == np.float32
    time_step = env.step(np.zeros(num_actions, dtype=np.float32))
    assert time_step.observation.shape == (dim,)
    assert np.isfinite(time_step.reward) and 0.0 <= time_step.reward <= 1.0


def test_time_limit_is_not_terminal_and_action_repeat_shortens_episodes() -> None:
    for repeat, expected_steps in ((1, 1000), (2, 500)):
        env = make_env("cartpole", "swingup", seed=0, action_repeat=repeat)
        time_step = env.reset()
        num_steps = 0
        while not time_step.last():
            time_step = env.step(np.zeros(1))
            num_steps += 1
            if not time_step.last():
                assert time_step.discount == 1.0
        assert num_steps == expected_steps
        assert time_step.discount == 1.0  # a time limit: bootstrap through it


def test_action_repeat_sums_rewards() -> None:
    single = wrappers.FlattenObservation(ReachEnv(seed=3))
    repeated = wrappers.FlattenObservation(wrappers.ActionRepeat(ReachEnv(seed=3), 2))
    single.reset(), repeated.reset()
    action = np.array([0.5])
    expected = single.step(action).reward + single.step(action).reward
    assert repeated.step(action).reward == pytest.approx(expected, abs=1e-12)


class _TerminatesAfterOne(dm_env.Environment):
    """Terminal (discount 0) after the first step."""

    def reset(self) -> dm_env.TimeStep:
        return dm_env.restart(np.zeros(1))

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        return dm_env.termination(1.0, np.zeros(1))

    def observation_spec(self):
        return specs.Array((1,), np.float64)

    def action_spec(self):
        return specs.BoundedArray((1,), np.float64, -1.0, 1.0)


def test_action_repeat_keeps_true_terminals_at_discount_zero() -> None:
    env = wrappers.ActionRepeat(_TerminatesAfterOne(), 3)
    env.reset()
    time_step = env.step(np.zeros(1))
    assert time_step.last() and time_step.discount == 0.0 and time_step.reward == 1.0


def test_same_seed_same_initial_state_different_seed_different() -> None:
    a = make_env("walker", "walk", seed=7).reset().observation
    b = make_env("walker", "walk", seed=7).reset().observation
    c = make_env("walker", "walk", seed=8).reset().observation
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-3


def test_random_state_restores_the_next_episode() -> None:
    env = make_env("cartpole", "swingup", seed=0)
    env.reset()
    saved = random_state(env).get_state()
    first = env.reset().observation
    random_state(env).set_state(saved)
    np.testing.assert_array_equal(env.reset().observation, first)


def test_bad_inputs_raise_clear_errors() -> None:
    with pytest.raises(ValueError, match="unknown dm_control task"):
        make_env("cartpole", "fly", seed=0)
    env = make_env("cartpole", "swingup", seed=0)
    env.reset()
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="not finite"):
        env.step(np.array([np.nan]))
    with pytest.raises(ValueError, match="action repeat"):
        make_env("cartpole", "swingup", seed=0, action_repeat=0)


def test_pixels_are_84x84x3_times_3_frames_uint8() -> None:
    env = make_env("cartpole", "swingup", seed=0, from_pixels=True, action_repeat=2)
    assert obs_shape(env) == (9, 84, 84)
    time_step = env.reset()
    obs = time_step.observation
    assert obs.shape == (9, 84, 84) and obs.dtype == np.uint8
    np.testing.assert_array_equal(obs[:3], obs[6:])  # the first frame fills the stack
    assert obs.std() > 1.0  # a real image, not a blank frame
    next_obs = env.step(np.ones(1)).observation
    np.testing.assert_array_equal(next_obs[:6], obs[3:])  # frames shift by one
    assert np.abs(next_obs[6:].astype(int) - obs[6:].astype(int)).sum() > 0


class _RecordsAction(_TerminatesAfterOne):
    """Remembers the last action; bounds [-1, 3] and [0, 0.5]."""

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        self.last_action = np.array(action)
        return super().step(action)

    def action_spec(self):
        return specs.BoundedArray((2,), np.float64, [-1.0, 0.0], [3.0, 0.5])


def test_action_rescale_maps_unit_box_onto_bounds() -> None:
    inner = _RecordsAction()
    env = wrappers.ActionCheck(wrappers.ActionRescale(inner))
    assert action_dim(env) == 2
    env.reset()
    env.step(np.array([-1.0, 1.0]))
    np.testing.assert_allclose(inner.last_action, [-1.0, 0.5])
    env.step(np.array([0.0, 0.0]))
    np.testing.assert_allclose(inner.last_action, [1.0, 0.25])
    env.step(np.array([5.0, -5.0]))  # clipped to the unit box first
    np.testing.assert_allclose(inner.last_action, [3.0, 0.0])
