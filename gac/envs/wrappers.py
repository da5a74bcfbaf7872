"""Small `dm_env` wrappers, one job each, chained by `gac.envs.dmc.make_env`.

Every wrapper keeps the `dm_env.Environment` interface (`reset`, `step`, `observation_spec`,
`action_spec`) and forwards unknown attributes to the environment it wraps, so `env.physics`
and `env.task` still reach the dm_control environment at the bottom of the chain.

Snapshots: `get_state()` returns everything the chain needs to continue an episode exactly as it
would have gone on, as tensors-free plain containers of numbers and numeric numpy arrays (a
checkpoint loads them with `torch.load(weights_only=True)`); `set_state(state)` puts it back
into an env built the same way. A wrapper that keeps nothing between steps forwards both; one
that does (`FrameStack`) nests the inner state under `"env"` beside its own. The bottom of the
chain is `ControlState` (a dm_control env) or the mock, which implements both itself.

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

    def get_state(self) -> dict[str, Any]:
        """The chain's state mid-episode (this wrapper keeps none of its own)."""
        return self.env.get_state()

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore `get_state()`."""
        self.env.set_state(state)

    def __getattr__(self, name: str) -> Any:
        if name == "env":  # not set yet (e.g. during unpickling): avoid infinite recursion
            raise AttributeError(name)
        return getattr(self.env, name)


class ControlState(Wrapper):
    """`get_state` / `set_state` for a dm_control `control.Environment` (the bottom of the chain).

    The state is
      - the MuJoCo integration state (`physics.get_state(sig=mjSTATE_INTEGRATION)`: time, qpos,
        qvel, act, the solver's warm start, ctrl, applied forces, mocap, equality flags). The
        plain `physics.get_state()` (qpos, qvel, act) is not enough: cheetah, walker and
        quadruped then drift in the last bits within a few steps;
      - the model arrays the suite's tasks rewrite at each episode start (`EPISODE_MODEL_FIELDS`:
        fish's, reacher's and swimmer's targets, finger turn's target site, point_mass's
        wrapping, quadruped escape's terrain);
      - the task's RandomState and the time limit's counters (`_step_count`, `_reset_next_step`).
    Restoring ends with `physics.forward()`, so every derived quantity (`mj_step1`'s, which a
    legacy Euler step reuses) is as the uninterrupted run had it.

    Limit: a task that keeps other per-episode state (Python attributes, other model arrays) is
    not covered; no suite task of gac's env configs does (cheetah's and hopper's
    `_timeout_progress` is written, never read).
    """

    EPISODE_MODEL_FIELDS = (
        "geom_pos",
        "geom_size",
        "site_pos",
        "site_size",
        "light_pos",
        "wrap_prm",
        "hfield_data",
    )

    def get_state(self) -> dict[str, Any]:
        env, model = self.env, self.env.physics.model
        return {
            "physics": env.physics.get_state(sig=_integration_state()),
            "model": {k: np.array(getattr(model, k)) for k in self.EPISODE_MODEL_FIELDS},
            "task_random": random_state_to_dict(env.task.random),
            "step_count": int(env._step_count),
            "reset_next_step": bool(env._reset_next_step),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        env, physics = self.env, self.env.physics
        for key, value in state["model"].items():
            getattr(physics.model, key)[...] = value
        contexts = physics._contexts  # a renderer's, if one was made (`.contexts` makes one)
        if contexts and physics.model.nhfield:  # it holds its own copy of the terrain
            import mujoco

            with contexts.gl.make_current() as ctx:
                for i in range(physics.model.nhfield):
                    ctx.call(mujoco.mjr_uploadHField, physics.model.ptr, contexts.mujoco.ptr, i)
        physics.set_state(np.asarray(state["physics"], np.float64), sig=_integration_state())
        physics.forward()
        random_state_from_dict(env.task.random, state["task_random"])
        env._step_count = int(state["step_count"])
        env._reset_next_step = bool(state["reset_next_step"])


def _integration_state() -> int:
    """MuJoCo's `mjSTATE_INTEGRATION` (imported here: gac.envs.dmc sets MUJOCO_GL first)."""
    import mujoco

    return int(mujoco.mjtState.mjSTATE_INTEGRATION)


def random_state_to_dict(random: np.random.RandomState) -> dict[str, Any]:
    """A RandomState's state as a dict of a str, numbers and a uint32 array (checkpoint-safe)."""
    return random.get_state(legacy=False)


def random_state_from_dict(random: np.random.RandomState, state: dict[str, Any]) -> None:
    """Restore `random_state_to_dict` into `random`."""
    random.set_state(state)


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

    def get_state(self) -> dict[str, Any]:
        """The stacked frames themselves `frames[num_frames, C, H, W]` (oldest first) beside
        the inner state: the frames of past steps cannot be rendered again."""
        return {"env": self.env.get_state(), "frames": np.stack(list(self._frames))}

    def set_state(self, state: dict[str, Any]) -> None:
        frames = np.asarray(state["frames"])
        if len(frames) != self.num_frames:
            raise ValueError(f"{len(frames)} frames saved, the stack holds {self.num_frames}")
        self.env.set_state(state["env"])
        self._frames.clear()
        self._frames.extend(np.ascontiguousarray(f) for f in frames)
