"""Small `dm_env` wrappers, one job each, chained by `gac.envs.dmc.make_env`.

Every wrapper keeps the `dm_env.Environment` interface (`reset`, `step`, `observation_spec`,
`action_spec`) and forwards unknown attributes to the environment it wraps, so `env.physics`
and `env.task` still reach the dm_control environment at the bottom of the chain.

Time limits: dm_control ends an episode at its time limit with `step_type=LAST` and
`discount=1.0`; only a true terminal state has `discount=0.0`. The wrappers keep that
distinction so learners bootstrap through time limits.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import dm_env
import numpy as np
from dm_env import specs


class Wrapper(dm_env.Environment):
    """Forwards everything to `self.env`; subclasses override what they change."""

    def __init__(self, env: dm_env.Environment) -> None:
        self.env = env

    def reset(self) -> dm_env.TimeStep:
        return self.env.reset()

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        return self.env.step(action)

    def observation_spec(self) -> Any:
        return self.env.observation_spec()

    def action_spec(self) -> specs.BoundedArray:
        return self.env.action_spec()

    def __getattr__(self, name: str) -> Any:
        if name == "env":  # not set yet (e.g. during unpickling): avoid infinite recursion
            raise AttributeError(name)
        return getattr(self.env, name)


class ActionRepeat(Wrapper):
    """Repeat each action `num_repeats` times; rewards add up, discounts multiply."""

    def __init__(self, env: dm_env.Environment, num_repeats: int) -> None:
        if num_repeats < 1:
            raise ValueError(f"action repeat must be >= 1, got {num_repeats}")
        super().__init__(env)
        self.num_repeats = int(num_repeats)

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        reward, discount = 0.0, 1.0
        for _ in range(self.num_repeats):
            time_step = self.env.step(action)
            reward += (time_step.reward or 0.0) * discount
            discount *= time_step.discount
            if time_step.last():
                break
        return time_step._replace(reward=reward, discount=discount)


class ActionRescale(Wrapper):
    """Expose actions in [-1, 1]^A and map them affinely onto the env's [minimum, maximum]."""

    def __init__(self, env: dm_env.Environment) -> None:
        super().__init__(env)
        inner = env.action_spec()
        self._low = np.broadcast_to(inner.minimum, inner.shape).astype(np.float64)
        self._high = np.broadcast_to(inner.maximum, inner.shape).astype(np.float64)
        self._spec = specs.BoundedArray(
            shape=inner.shape, dtype=np.float32, minimum=-1.0, maximum=1.0, name="action"
        )

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        action = np.asarray(action, dtype=np.float64)
        return self.env.step(self._low + 0.5 * (action + 1.0) * (self._high - self._low))

    def action_spec(self) -> specs.BoundedArray:
        return self._spec


class ActionCheck(Wrapper):
    """Cast actions to the spec's dtype and reject wrong shapes or non-finite values."""

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        spec = self.env.action_spec()
        action = np.asarray(action, dtype=spec.dtype)
        if action.shape != spec.shape:
            raise ValueError(f"action has shape {action.shape}, the env expects {spec.shape}")
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action is not finite: {action}")
        return self.env.step(np.clip(action, spec.minimum, spec.maximum))


def flatten_observation(observation: Any, keys: list[str]) -> np.ndarray:
    """The observation dict's arrays at `keys`, in that order, as one float32 vector `[D]`."""
    return np.concatenate([np.asarray(observation[k]).ravel() for k in keys]).astype(np.float32)


class FlattenObservation(Wrapper):
    """Concatenate the observation dict (in spec order) into one float32 vector `obs[D]`."""

    def __init__(self, env: dm_env.Environment) -> None:
        super().__init__(env)
        obs_spec = env.observation_spec()
        self._keys = list(obs_spec.keys())
        dim = sum(int(np.prod(obs_spec[k].shape)) for k in self._keys)
        self._spec = specs.Array(shape=(dim,), dtype=np.float32, name="observation")

    @property
    def keys(self) -> list[str]:
        """The observation dict's keys, in the order they are concatenated."""
        return list(self._keys)

    def _flatten(self, time_step: dm_env.TimeStep) -> dm_env.TimeStep:
        return time_step._replace(
            observation=flatten_observation(time_step.observation, self._keys)
        )

    def reset(self) -> dm_env.TimeStep:
        return self._flatten(self.env.reset())

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        return self._flatten(self.env.step(action))

    def observation_spec(self) -> specs.Array:
        return self._spec


class PixelObservation(Wrapper):
    """Replace the observation by a rendered frame `obs[3, H, W]` (uint8, channels first)."""

    def __init__(self, env: dm_env.Environment, image_size: int = 84, camera_id: int = 0) -> None:
        super().__init__(env)
        self.image_size = int(image_size)
        self.camera_id = int(camera_id)
        self._spec = specs.BoundedArray(
            shape=(3, self.image_size, self.image_size),
            dtype=np.uint8,
            minimum=0,
            maximum=255,
            name="pixels",
        )

    def _render(self, time_step: dm_env.TimeStep) -> dm_env.TimeStep:
        frame = self.env.physics.render(
            height=self.image_size, width=self.image_size, camera_id=self.camera_id
        )
        return time_step._replace(observation=np.ascontiguousarray(frame.transpose(2, 0, 1)))

    def reset(self) -> dm_env.TimeStep:
        return self._render(self.env.reset())

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        return self._render(self.env.step(action))

    def observation_spec(self) -> specs.BoundedArray:
        return self._spec


class FrameStack(Wrapper):
    """Stack the last `num_frames` observations along axis 0: `obs[num_frames * C, H, W]`."""

    def __init__(self, env: dm_env.Environment, num_frames: int) -> None:
        if num_frames < 1:
            raise ValueError(f"frame stack must be >= 1, got {num_frames}")
        super().__init__(env)
        self.num_frames = int(num_frames)
        self._frames: deque[np.ndarray] = deque(maxlen=self.num_frames)
        inner = env.observation_spec()
        shape = (inner.shape[0] * self.num_frames, *inner.shape[1:])
        self._spec = specs.BoundedArray(
            shape=shape, dtype=inner.dtype, minimum=0, maximum=255, name="pixels"
        )

    def _stacked(self, time_step: dm_env.TimeStep) -> dm_env.TimeStep:
        return time_step._replace(observation=np.concatenate(list(self._frames), axis=0))

    def reset(self) -> dm_env.TimeStep:
        time_step = self.env.reset()
        for _ in range(self.num_frames):  # the first frame fills the stack
            self._frames.append(time_step.observation)
        return self._stacked(time_step)

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        time_step = self.env.step(action)
        self._frames.append(time_step.observation)
        return self._stacked(time_step)

    def observation_spec(self) -> specs.BoundedArray:
        return self._spec
