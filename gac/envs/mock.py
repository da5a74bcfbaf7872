"""A tiny pure-numpy `dm_env` for fast tests of the DMC stack: move a point to a goal.

State: position `x` in [-1, 1] (starts at 0) and a goal `g` drawn uniformly in [-1, 1] each
episode. Observation `obs = [x, g]` (dict with one key, like dm_control). Action `a` in [-1, 1]:
`x <- clip(x + 0.25 a, -1, 1)`. Reward `1 - min(|x - g|, 1)` in [0, 1] after each step.
Episodes end by time limit after `episode_length` steps (`discount=1`, not terminal), so the best
return is close to `episode_length` and a uniformly random policy gets about half of it.
`get_state()` / `set_state()` snapshot an episode in progress, as `gac.envs.wrappers` does for
dm_control envs.
"""

from __future__ import annotations

import collections
from typing import Any

import dm_env
import numpy as np
from dm_env import specs


class ReachEnv(dm_env.Environment):
    """1-D reach task; `random` is the RandomState of initial states, like dm_control's tasks."""

    def __init__(self, task: str = "reach", seed: int = 0, episode_length: int = 50) -> None:
        if task != "reach":
            raise ValueError(f"unknown mock task {task!r}; options: reach")
        self.random = np.random.RandomState(seed)
        self.episode_length = int(episode_length)
        self._x = 0.0
        self._goal = 0.0
        self._t = 0
        self._needs_reset = True

    def _observation(self) -> collections.OrderedDict:
        return collections.OrderedDict(state=np.array([self._x, self._goal], dtype=np.float64))

    def reset(self) -> dm_env.TimeStep:
        self._x = 0.0
        self._goal = float(self.random.uniform(-1.0, 1.0))
        self._t = 0
        self._needs_reset = False
        return dm_env.restart(self._observation())

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        if self._needs_reset:
            return self.reset()
        a = float(np.clip(np.asarray(action).reshape(-1)[0], -1.0, 1.0))
        self._x = float(np.clip(self._x + 0.25 * a, -1.0, 1.0))
        self._t += 1
        reward = 1.0 - min(abs(self._x - self._goal), 1.0)
        if self._t >= self.episode_length:
            self._needs_reset = True
            return dm_env.truncation(reward, self._observation())  # time limit: discount 1
        return dm_env.transition(reward, self._observation())

    def get_state(self) -> dict[str, Any]:
        """Position, goal, time, whether the next step resets, and the RandomState."""
        return {
            "x": self._x,
            "goal": self._goal,
            "t": self._t,
            "needs_reset": self._needs_reset,
            "random": self.random.get_state(legacy=False),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore `get_state()`."""
        self._x, self._goal = float(state["x"]), float(state["goal"])
        self._t, self._needs_reset = int(state["t"]), bool(state["needs_reset"])
        self.random.set_state(state["random"])

    def observation_spec(self) -> collections.OrderedDict:
        return collections.OrderedDict(state=specs.Array((2,), np.float64, name="state"))

    def action_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray((1,), np.float64, minimum=-1.0, maximum=1.0, name="action")
