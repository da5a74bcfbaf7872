"""Replay buffer: flat transitions in numpy arrays, uniform sampling, state_dict for checkpoints."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from gac.data.batches import TransitionBatch, to_batch

INITIAL_ROWS = 4096

FieldSpec = dict[str, tuple[tuple[int, ...], np.dtype | type]]  # name -> (row shape, dtype)


class RowRing:
    """`capacity` rows of named numpy fields in a ring: storage grows by doubling up to
    `capacity` (a large capacity costs memory only when used), then the oldest row is
    overwritten. The row store of `ReplayBuffer` and `FrameStackReplay`."""

    def __init__(self, fields: FieldSpec, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.fields = {k: (tuple(shape), np.dtype(dtype)) for k, (shape, dtype) in fields.items()}
        self.capacity = int(capacity)
        self.size = 0
        self.next = 0  # slot the next row is written to
        self.storage = self._allocate(min(self.capacity, INITIAL_ROWS))

    def _allocate(self, n: int) -> dict[str, np.ndarray]:
        return {k: np.empty((n, *shape), dtype) for k, (shape, dtype) in self.fields.items()}

    def append(self, **values: Any) -> int:
        """Write one row (every field) at `next`; returns its slot."""
        allocated = len(next(iter(self.storage.values())))
        if self.next >= allocated:  # grow: only before the ring is full
            new = self._allocate(min(self.capacity, 2 * allocated))
            for k, v in self.storage.items():
                new[k][:allocated] = v
            self.storage = new
        slot = self.next
        for k in self.fields:
            self.storage[k][slot] = values[k]
        self.next = (self.next + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)
        return slot

    def clear(self) -> None:
        """Forget every row (the storage stays allocated)."""
        self.size = self.next = 0

    def sample_indices(self, batch_size: int, rng: np.random.Generator) -> np.ndarray:
        """`batch_size` slots drawn uniformly with replacement (ValueError when empty)."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        return rng.integers(0, self.size, size=batch_size)

    def take(self, idx: np.ndarray, names: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
        """The rows at `idx` of the `names` fields (all by default)."""
        return {k: self.storage[k][idx] for k in names or tuple(self.fields)}

    def state_dict(self) -> dict[str, Any]:
        """The filled rows and the write position (for checkpoints)."""
        return {
            "size": self.size,
            "next": self.next,
            "capacity": self.capacity,
            **{k: v[: self.size].copy() for k, v in self.storage.items()},
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a `state_dict()` (ValueError for another capacity)."""
        if int(state["capacity"]) != self.capacity:
            raise ValueError(f"replay capacity {state['capacity']} != {self.capacity}")
        size = int(state["size"])
        self.storage = self._allocate(min(self.capacity, max(size, INITIAL_ROWS)))
        for k in self.fields:
            self.storage[k][:size] = state[k]
        self.size, self.next = size, int(state["next"])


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
        self.obs_shape = tuple(obs_shape)
        self.action_dim = int(action_dim)
        self.obs_dtype = np.dtype(obs_dtype)
        self._rows = RowRing(
            {
                "obs": (self.obs_shape, self.obs_dtype),
                "action": ((self.action_dim,), np.float32),
                "reward": ((), np.float32),
                "next_obs": (self.obs_shape, self.obs_dtype),
                "discount": ((), np.float32),
            },
            capacity,
        )
        self.capacity = self._rows.capacity

    def __len__(self) -> int:
        return self._rows.size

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
        self._rows.append(
            obs=obs, action=action, reward=reward, next_obs=next_obs, discount=discount
        )

    def sample(
        self,
        batch_size: int,
        rng: np.random.Generator,
        device: torch.device | str = "cpu",
    ) -> TransitionBatch:
        """Draw `batch_size` transitions uniformly with replacement; `next_action` is None."""
        return to_batch(self._rows.take(self._rows.sample_indices(batch_size, rng)), device)

    def clear(self) -> None:
        """Forget every transition (a learner restarted from scratch, `Agent.restart_point`)."""
        self._rows.clear()

    def state_dict(self) -> dict[str, Any]:
        """The filled part of the storage plus the write position (for checkpoints)."""
        return self._rows.state_dict()

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a `state_dict()`; raises ValueError when shapes or capacity disagree."""
        if tuple(state["obs"].shape[1:]) != self.obs_shape:
            raise ValueError(f"replay obs shape {state['obs'].shape[1:]} != {self.obs_shape}")
        self._rows.load_state_dict(state)
