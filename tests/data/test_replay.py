"""Replay buffer: shapes, ring overwrite, growth, state_dict round trip, errors; batches."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from gac.data.batches import TransitionBatch, to_batch
from gac.data.replay import ReplayBuffer


def _fill(replay: ReplayBuffer, num: int, start: int = 0) -> None:
    for i in range(start, start + num):
        obs = np.full(replay.obs_shape, i, dtype=np.float32)
        replay.add(obs, np.array([i, -i], dtype=np.float32), float(i), obs + 1, float(i % 2))


def test_sample_shapes_and_contents() -> None:
    replay = ReplayBuffer((3,), 2, capacity=100)
    _fill(replay, 10)
    batch = replay.sample(32, np.random.default_rng(0))
    assert isinstance(batch, TransitionBatch)
    assert batch.obs.shape == (32, 3) and batch.next_obs.shape == (32, 3)
    assert batch.action.shape == (32, 2)
    assert batch.reward.shape == (32, 1) and batch.discount.shape == (32, 1)
    assert batch.next_action is None
    i = batch.reward[:, 0]
    torch.testing.assert_close(batch.obs[:, 0], i)
    torch.testing.assert_close(batch.next_obs[:, 0], i + 1)
    torch.testing.assert_close(batch.action[:, 1], -i)
    torch.testing.assert_close(batch.discount[:, 0], i % 2)


def test_ring_overwrites_oldest_and_grows_past_initial_allocation() -> None:
    replay = ReplayBuffer((1,), 2, capacity=10)
    _fill(replay, 25)
    assert len(replay) == 10
    rewards = set(replay.sample(500, np.random.default_rng(0)).reward[:, 0].tolist())
    assert rewards == set(float(i) for i in range(15, 25))
    big = ReplayBuffer((1,), 2, capacity=10_000)
    _fill(big, 5000)  # past the first 4096-row allocation
    assert len(big) == 5000
    assert big.sample(2000, np.random.default_rng(1)).reward.max() > 4096


def test_state_dict_round_trip_gives_identical_samples() -> None:
    replay = ReplayBuffer((2,), 2, capacity=50)
    _fill(replay, 60)
    restored = ReplayBuffer((2,), 2, capacity=50)
    restored.load_state_dict(replay.state_dict())
    a = replay.sample(16, np.random.default_rng(5))
    b = restored.sample(16, np.random.default_rng(5))
    for x, y in zip(a[:5], b[:5], strict=True):
        torch.testing.assert_close(x, y)
    _fill(replay, 1, start=100), _fill(restored, 1, start=100)  # same write position
    torch.testing.assert_close(
        replay.sample(50, np.random.default_rng(6)).reward,
        restored.sample(50, np.random.default_rng(6)).reward,
    )


def test_pixel_storage_keeps_uint8() -> None:
    replay = ReplayBuffer((9, 84, 84), 1, capacity=8, obs_dtype=np.uint8)
    frame = np.full((9, 84, 84), 255, dtype=np.uint8)
    replay.add(frame, np.zeros(1), 0.0, frame, 1.0)
    assert replay.state_dict()["obs"].dtype == np.uint8
    assert float(replay.sample(2, np.random.default_rng(0)).obs.max()) == 255.0


def test_errors() -> None:
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer((3,), 1, capacity=0)
    replay = ReplayBuffer((3,), 1, capacity=5)
    with pytest.raises(ValueError, match="empty"):
        replay.sample(1, np.random.default_rng(0))
    with pytest.raises(ValueError, match="obs shapes"):
        replay.add(np.zeros(4), np.zeros(1), 0.0, np.zeros(4), 1.0)
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer((3,), 1, capacity=6).load_state_dict(replay.state_dict())
    with pytest.raises(ValueError, match="missing field"):
        to_batch({"obs": np.zeros((1, 3))})
