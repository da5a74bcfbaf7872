"""Replay buffer for stacked pixels that stores each uint8 frame once.

`FrameStack` observations `obs[K*C, H, W]` overlap: `next_obs` is `obs` shifted by one frame, and
consecutive steps of an episode share K-1 frames. `ReplayBuffer` stores `obs` and `next_obs`
whole: for 84x84x3 frames stacked 3 that is 2 x 63.5 KB per transition. `FrameStackReplay` stores
the newest frame of each step (21.2 KB), the first frame of each episode and 32 bytes of frame ids:
about 21.3 KB per transition (21,274 B with 500-step episodes and A = 6, action, reward and
discount included; see `bytes_per_transition`), 6x less.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from gac.data.batches import TransitionBatch, to_batch
from gac.data.replay import INITIAL_ROWS, RowRing


class FrameStackReplay:
    """A ring buffer of `capacity` transitions of `FrameStack` pixels, each frame stored once.

    Frames `frames[F, C, H, W]` (uint8) form a ring addressed by a running frame id (slot =
    id % F); transition i keeps `frame_ids[i] = ids of frames (t-K+1 .. t, t+1)`, so
    `obs = frames[ids[:K]]` and `next_obs = frames[ids[1:]]`. Frame ids never decrease from one
    transition to the next, so the frames in use are one range of ids, from the oldest
    transition's first to the newest: the frame ring grows rather than overwrite one of them, and
    only whole transitions are evicted, oldest first, in the same slots as `ReplayBuffer` (the same
    sampling indices and, from the same adds, bit-identical batches).
    """

    def __init__(
        self, obs_shape: tuple[int, ...], action_dim: int, capacity: int, frame_stack: int
    ) -> None:
        if frame_stack < 1:
            raise ValueError(f"frame stack must be >= 1, got {frame_stack}")
        obs_shape = tuple(int(n) for n in obs_shape)
        if not obs_shape or obs_shape[0] % frame_stack:
            raise ValueError(
                f"obs shape {obs_shape}: channels not divisible by frame stack {frame_stack}"
            )
        self.obs_shape = obs_shape
        self.action_dim = int(action_dim)
        self.frame_stack = int(frame_stack)
        self._rows = RowRing(
            {
                "frame_ids": ((self.frame_stack + 1,), np.int64),
                "action": ((self.action_dim,), np.float32),
                "reward": ((), np.float32),
                "discount": ((), np.float32),
            },
            capacity,
        )
        self.capacity = self._rows.capacity
        self.frame_shape = (obs_shape[0] // frame_stack, *obs_shape[1:])  # (C, H, W)
        # Frames for `capacity` steps of episodes of >= 64 steps; shorter episodes grow it further.
        self._frame_target = self.capacity + self.capacity // 64 + self.frame_stack
        self._num_frames = 0  # id the next stored frame gets
        self._frames = self._allocate_frames(min(self._frame_target, INITIAL_ROWS))

    def _allocate_frames(self, n: int) -> np.ndarray:
        return np.empty((n, *self.frame_shape), dtype=np.uint8)

    def __len__(self) -> int:
        return self._rows.size

    # ----- frame bookkeeping ----------------------------------------------------------------
    def _oldest_frame(self) -> int:
        """Id of the oldest frame in use: the oldest transition's first."""
        if self._rows.size == 0:
            return self._num_frames
        return int(
            self._rows.storage["frame_ids"][
                self._rows.next if self._rows.size == self.capacity else 0, 0
            ]
        )

    def _oldest_kept_frame(self, new_first: int) -> int:
        """Id of the oldest frame in use once the next add has evicted the oldest transition
        (when full); `new_first` is the new transition's first frame id."""
        if self._rows.size < self.capacity:
            return min(self._oldest_frame(), new_first)
        if self.capacity == 1:
            return new_first
        return int(self._rows.storage["frame_ids"][(self._rows.next + 1) % self.capacity, 0])

    def _live_frames(self, oldest: int) -> tuple[np.ndarray, np.ndarray]:
        """Frames with ids `oldest .. _num_frames - 1`, in order, as two views of the ring."""
        start, n = oldest % len(self._frames), self._num_frames - oldest
        head = self._frames[start : start + n]
        return head, self._frames[: n - len(head)]

    def _reserve_frames(self, num_new: int, oldest: int) -> int:
        """Make room for `num_new` frames without overwriting ids >= `oldest`. Growing moves the
        frames in use to the front and renumbers them from 0; returns the shift (0 or `oldest`)."""
        live, allocated = self._num_frames - oldest, len(self._frames)
        if live + num_new <= allocated:
            return 0
        if allocated < self._frame_target:
            size = min(2 * allocated, self._frame_target)
        else:  # episodes shorter than 64 steps: each start costs one more frame
            size = allocated + allocated // 4
        frames = self._allocate_frames(max(size, live + num_new))
        head, tail = self._live_frames(oldest)
        frames[: len(head)] = head
        frames[len(head) : live] = tail
        self._frames = frames
        self._rows.storage["frame_ids"][: self._rows.size] -= oldest
        self._num_frames = live
        return oldest

    def _stack(self, ids: np.ndarray) -> np.ndarray:
        """Frames `ids[..., K]` stacked along channels: `[..., K*C, H, W]`."""
        frames = self._frames[ids % len(self._frames)]
        return frames.reshape(*ids.shape[:-1], *self.obs_shape)

    # ----- the buffer -----------------------------------------------------------------------
    def add(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        discount: float,
    ) -> None:
        """Store one transition; `obs`/`next_obs` are `[K*C, H, W]` as `FrameStack` gives them
        (`next_obs` is `obs` shifted by one frame), `action` is `[A]`. An `obs` that is not the
        previous `next_obs` starts an episode: its frames are stored too."""
        if np.shape(obs) != self.obs_shape or np.shape(next_obs) != self.obs_shape:
            raise ValueError(
                f"obs shapes {np.shape(obs)}, {np.shape(next_obs)} != replay's {self.obs_shape}"
            )
        obs, next_obs = np.asarray(obs), np.asarray(next_obs)
        shared = (self.frame_stack - 1) * self.frame_shape[0]  # channels obs and next_obs share
        if not np.array_equal(next_obs[:shared], obs[obs.shape[0] - shared :]):
            raise ValueError("next_obs is not obs shifted by one frame (FrameStack order)")
        new_frames: list[np.ndarray] = []
        last_ids = self._rows.storage["frame_ids"][
            self._rows.next - 1, 1:
        ]  # slot -1: the ring's last
        if self._rows.size > 0 and np.array_equal(obs, self._stack(last_ids)):
            obs_ids = last_ids.tolist()  # same episode: reuse the previous frames
        else:  # an episode start: store obs's frames, a run of equal ones once (reset repeats)
            frames = obs.reshape(self.frame_stack, *self.frame_shape)
            obs_ids = []
            for j, frame in enumerate(frames):
                if j == 0 or not np.array_equal(frame, frames[j - 1]):
                    new_frames.append(frame)
                obs_ids.append(self._num_frames + len(new_frames) - 1)
        new_frames.append(next_obs[shared:])
        ids = np.array([*obs_ids, self._num_frames + len(new_frames) - 1], dtype=np.int64)
        ids -= self._reserve_frames(len(new_frames), self._oldest_kept_frame(int(ids[0])))
        slots = (self._num_frames + np.arange(len(new_frames))) % len(self._frames)
        self._frames[slots] = np.stack(new_frames)
        self._num_frames += len(new_frames)

        self._rows.append(frame_ids=ids, action=action, reward=reward, discount=discount)

    def sample(
        self,
        batch_size: int,
        rng: np.random.Generator,
        device: torch.device | str = "cpu",
    ) -> TransitionBatch:
        """Draw `batch_size` transitions uniformly with replacement; `next_action` is None."""
        idx = self._rows.sample_indices(batch_size, rng)
        ids = self._rows.storage["frame_ids"][idx]  # [B, K + 1]
        frames = self._frames[ids % len(self._frames)]  # [B, K + 1, C, H, W], one gather
        shape = (batch_size, *self.obs_shape)
        arrays = self._rows.take(idx, ("action", "reward", "discount"))
        return to_batch(
            {
                **arrays,
                "obs": frames[:, :-1].reshape(shape),
                "next_obs": frames[:, 1:].reshape(shape),
            },
            device,
        )

    @property
    def bytes_per_transition(self) -> float:
        """Bytes stored per stored transition: the frames in use plus each transition's frame
        ids, action, reward and discount (0 when empty). About one frame, C*H*W."""
        size = self._rows.size
        if size == 0:
            return 0.0
        frame_bytes = (self._num_frames - self._oldest_frame()) * self._frames[0].nbytes
        row_bytes = sum(v[0].nbytes for v in self._rows.storage.values())
        return (frame_bytes + size * row_bytes) / size

    def state_dict(self) -> dict[str, Any]:
        """The frames in use (ids renumbered from 0), the filled rows and the write position."""
        oldest = self._oldest_frame()
        state = self._rows.state_dict()
        state["frame_ids"] -= oldest
        return {**state, "frames": np.concatenate(self._live_frames(oldest))}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a `state_dict()`; raises ValueError when shapes or capacity disagree."""
        frames, ids = state["frames"], state["frame_ids"]
        stack, frame_shape = ids.shape[1] - 1, tuple(frames.shape[1:])
        if stack != self.frame_stack or frame_shape != self.frame_shape:
            raise ValueError(
                f"replay stacks {stack} frames of shape {frame_shape}, "
                f"not {self.frame_stack} of shape {self.frame_shape}"
            )
        self._rows.load_state_dict(state)
        self._frames = self._allocate_frames(
            max(len(frames), min(self._frame_target, INITIAL_ROWS))
        )
        self._frames[: len(frames)] = frames
        self._num_frames = len(frames)
