"""Replay buffer: flat transitions in numpy arrays, uniform sampling, state_dict for checkpoints."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from gac.data.batches import TransitionBatch, to_batch

_FIELDS = ("obs", "action", "reward", "next_obs", "discount")


class ReplayBuffer:
    """A ring buffer of (obs, action, reward, next_obs, discount) transitions.

    Storage grows by doubling up to `capacity`, so a large capacity costs memory only when used.
    Once full, the oldest transitions are overwritten. `discount` is the env's continuation flag
    (1 at time limits, 0 at true terminals), see `TransitionBatch`.
    """

    def __init__(
        self,
        obs_shape: tuple[int, ...],
        action_dim: int,
        capacity: int,
        obs_dtype: np.dtype | type = np.float32,
    ) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.obs_shape = tuple(obs_shape)
        self.action_dim = int(action_dim)
        self.capacity = int(capacity)
        self.obs_dtype = np.dtype(obs_dtype)
        self._size = 0
        self._next = 0  # index the next transition is written to
        self._storage = self._allocate(min(self.capacity, 4096))

    def _allocate(self, n: int) -> dict[str, np.ndarray]:
        return {
            "obs": np.empty((n, *self.obs_shape), dtype=self.obs_dtype),
            "action": np.empty((n, self.action_dim), dtype=np.float32),
            "reward": np.empty((n,), dtype=np.float32),
            "next_obs": np.empty((n, *self.obs_shape), dtype=self.obs_dtype),
            "discount": np.empty((n,), dtype=np.float32),
        }

    def _grow(self) -> None:
        allocated = len(self._storage["reward"])
        new = self._allocate(min(self.capacity, 2 * allocated))
        for k, v in self._storage.items():
            new[k][:allocated] = v
        self._storage = new

    def __len__(self) -> int:
        return self._size

    def add(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        discount: float,
    ) -> None:
        """Store one transition; `obs`/`next_obs` have `obs_shape`, `action` has `[A]`."""
        if np.shape(obs) != self.obs_shape or np.shape(next_obs) != self.obs_shape:
            raise ValueError(
                f"obs shapes {np.shape(obs)}, {np.shape(next_obs)} != replay's {self.obs_shape}"
            )
        if self._next >= len(self._storage["reward"]):
            self._grow()
        i = self._next
        self._storage["obs"][i] = obs
        self._storage["action"][i] = action
        self._storage["reward"][i] = reward
        self._storage["next_obs"][i] = next_obs
        self._storage["discount"][i] = discount
        self._next = (self._next + 1) % self.capacity
        self._size = min(self._size + 1, self.capacity)

    def sample(
        self,
        batch_size: int,
        rng: np.random.Generator,
        device: torch.device | str = "cpu",
    ) -> TransitionBatch:
        """Draw `batch_size` transitions uniformly with replacement; `next_action` is None."""
        if self._size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        idx = rng.integers(0, self._size, size=batch_size)
        return to_batch({k: self._storage[k][idx] for k in _FIELDS}, device)

    def state_dict(self) -> dict[str, Any]:
        """The filled part of the storage plus the write position (for checkpoints)."""
        return {
            "size": self._size,
            "next": self._next,
            "capacity": self.capacity,
            **{k: self._storage[k][: self._size].copy() for k in _FIELDS},
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a `state_dict()`; raises ValueError when shapes or capacity disagree."""
        if int(state["capacity"]) != self.capacity:
            raise ValueError(f"replay capacity {state['capacity']} != {self.capacity}")
        size = int(state["size"])
        if tuple(state["obs"].shape[1:]) != self.obs_shape:
            raise ValueError(f"replay obs shape {state['obs'].shape[1:]} != {self.obs_shape}")
        self._storage = self._allocate(min(self.capacity, max(size, 4096)))
        for k in _FIELDS:
            self._storage[k][:size] = state[k]
        self._size = size
        self._next = int(state["next"])
