"""FrameStackReplay: exact stacks from the real FrameStack, ring overwrite, bytes per transition,
state_dict round trip, errors; batches bit-identical to ReplayBuffer's from the same adds."""

from __future__ import annotations

import dm_env
import numpy as np
import pytest
import torch
from dm_env import specs

from gac.data.frame_replay import FrameStackReplay
from gac.data.replay import ReplayBuffer
from gac.envs.wrappers import FrameStack

FRAME = (3, 8, 8)  # C, H, W
LENGTHS = [1, 2, 5, 1, 7, 2, 30, 1, 3, 12, 2, 1, 4]  # episodes, some shorter than the stack


class RandomFrames(dm_env.Environment):
    """Random uint8 frames; episode e lasts `lengths[e]` steps and ends in a true terminal
    (discount 0) when e is odd, at a time limit (discount 1) otherwise."""

    def __init__(self, lengths: list[int], frame: tuple[int, ...], levels: int, seed: int) -> None:
        self.lengths, self.frame, self.levels = lengths, frame, levels
        self.rng = np.random.default_rng(seed)
        self.episode, self.t = -1, 0

    def _frame(self) -> np.ndarray:
        return self.rng.integers(0, self.levels, size=self.frame, dtype=np.uint8)

    def reset(self) -> dm_env.TimeStep:
        self.episode, self.t = self.episode + 1, 0
        return dm_env.restart(self._frame())

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        self.t += 1
        if self.t < self.lengths[self.episode]:
            return dm_env.transition(0.0, self._frame())
        end = dm_env.termination if self.episode % 2 else dm_env.truncation
        return end(0.0, self._frame())

    def observation_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray(self.frame, np.uint8, 0, 255)

    def action_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray((2,), np.float32, -1.0, 1.0)


def rollout(
    lengths: list[int], k: int, frame: tuple[int, ...] = FRAME, levels: int = 256, seed: int = 0
) -> list[tuple]:
    """(obs, action, reward, next_obs, discount) of every step through the real `FrameStack`;
    transition i has reward i and action (i, -i), its id."""
    env = FrameStack(RandomFrames(lengths, frame, levels, seed), k)
    transitions = []
    for _ in lengths:
        time_step = env.reset()
        while not time_step.last():
            i = len(transitions)
            action = np.array([i, -i], dtype=np.float32)
            next_step = env.step(action)
            transitions.append(
                (time_step.observation, action, float(i), next_step.observation, next_step.discount)
            )
            time_step = next_step
    return transitions


def fill(replay: FrameStackReplay | ReplayBuffer, transitions: list[tuple]) -> None:
    for transition in transitions:
        replay.add(*transition)


def assert_stored(batch, transitions: list[tuple], allowed: set[int] | None = None) -> np.ndarray:
    """Every row of `batch` equals the transition its reward names, bit for bit; returns the ids."""
    ids = batch.reward[:, 0].long().numpy()
    if allowed is not None:
        assert set(ids.tolist()) <= allowed
    for field, j in (("obs", 0), ("action", 1), ("reward", 2), ("next_obs", 3), ("discount", 4)):
        expected = torch.as_tensor(np.stack([np.asarray(transitions[i][j]) for i in ids])).float()
        assert torch.equal(getattr(batch, field).reshape(expected.shape), expected), field
    return ids


@pytest.mark.parametrize(
    "k, frame, levels",
    [(3, FRAME, 256), (1, FRAME, 256), (4, (1, 1, 1), 2)],  # levels=2: frames repeat by chance
)
def test_every_sample_is_a_stored_transition_and_all_are_sampled(k, frame, levels) -> None:
    transitions = rollout(LENGTHS, k, frame, levels)
    replay = FrameStackReplay((k * frame[0], *frame[1:]), 2, capacity=1000, frame_stack=k)
    fill(replay, transitions)
    assert len(replay) == len(transitions) == sum(LENGTHS)
    batch = replay.sample(20_000, np.random.default_rng(0))
    assert batch.obs.shape == (20_000, k * frame[0], *frame[1:]) and batch.next_action is None
    ids = assert_stored(batch, transitions)
    counts = np.bincount(ids, minlength=len(transitions))  # uniform: 20000 / 71 = 282 each
    assert counts.min() > 200 and counts.max() < 370


def test_episode_starts_that_are_not_resets_store_their_whole_stack() -> None:
    transitions = rollout(LENGTHS, 3)
    kept = [t for i, t in enumerate(transitions) if i % 4 != 2]  # gaps: mid-episode starts
    replay = FrameStackReplay((9, 8, 8), 2, capacity=1000, frame_stack=3)
    fill(replay, kept)
    assert_stored(replay.sample(2000, np.random.default_rng(1)), transitions)


@pytest.mark.parametrize("capacity", [1, 2, 7, 20])
def test_wrapped_ring_returns_only_the_newest_transitions_exactly(capacity: int) -> None:
    lengths = [40, *LENGTHS, *[1, 2] * 10, 25]  # long, then many short episodes: the frames grow
    transitions = rollout(lengths, 3)
    replay = FrameStackReplay((9, 8, 8), 2, capacity=capacity, frame_stack=3)
    rng = np.random.default_rng(2)
    for n, transition in enumerate(transitions, start=1):
        replay.add(*transition)
        assert len(replay) == min(n, capacity)
        if n % 5 == 0 or n == len(transitions):
            newest = set(range(max(0, n - capacity), n))
            ids = assert_stored(replay.sample(200, rng), transitions, allowed=newest)
            assert set(ids.tolist()) == newest  # and every one of them can be drawn
    frame_bytes = np.prod(FRAME)  # overwritten frames are gone: at most K + 1 frames a transition
    assert replay.bytes_per_transition * len(replay) < 4 * frame_bytes * capacity + 3 * frame_bytes


def test_batches_equal_replay_buffer_batches_from_the_same_adds() -> None:
    transitions = rollout(LENGTHS, 3)
    frames = FrameStackReplay((9, 8, 8), 2, capacity=30, frame_stack=3)
    flat = ReplayBuffer((9, 8, 8), 2, capacity=30, obs_dtype=np.uint8)
    fill(frames, transitions), fill(flat, transitions)
    a = frames.sample(512, np.random.default_rng(3))
    b = flat.sample(512, np.random.default_rng(3))
    for name, x, y in zip(a._fields[:5], a[:5], b[:5], strict=True):
        assert torch.equal(x, y), name


def test_grows_past_the_first_allocations() -> None:
    transitions = rollout([3000, 2500], 2, frame=(1, 2, 2))
    replay = FrameStackReplay((2, 2, 2), 2, capacity=10_000, frame_stack=2)
    fill(replay, transitions)  # past the first 4096 rows and 4096 frames
    assert len(replay) == 5500
    ids = assert_stored(replay.sample(2000, np.random.default_rng(4)), transitions)
    assert ids.max() > 4096


def test_bytes_per_transition_is_about_one_frame() -> None:
    k, action_dim, lengths = 3, 2, [100, 100, 100]
    transitions = rollout(lengths, k)
    replay = FrameStackReplay((9, 8, 8), action_dim, capacity=1000, frame_stack=k)
    assert replay.bytes_per_transition == 0.0
    fill(replay, transitions)
    frame = int(np.prod(FRAME))  # 192 bytes
    frames_stored = sum(n + 1 for n in lengths)  # each step's newest frame + each reset frame
    row = 8 * (k + 1) + 4 * action_dim + 4 + 4  # frame ids, action, reward, discount
    assert replay.bytes_per_transition == (frames_stored * frame + 300 * row) / 300
    assert frame < replay.bytes_per_transition < 1.5 * frame
    flat = ReplayBuffer((9, 8, 8), action_dim, capacity=1000, obs_dtype=np.uint8)
    fill(flat, transitions)
    state = flat.state_dict()
    assert (state["obs"].nbytes + state["next_obs"].nbytes) / len(flat) == 2 * k * frame


def test_state_dict_round_trip_gives_identical_samples() -> None:
    transitions = rollout([*LENGTHS, 9, 1], 3)
    replay = FrameStackReplay((9, 8, 8), 2, capacity=25, frame_stack=3)
    fill(replay, transitions[:-10])  # wrapped
    state = replay.state_dict()
    restored = FrameStackReplay((9, 8, 8), 2, capacity=25, frame_stack=3)
    restored.load_state_dict(state)
    assert len(restored) == len(replay) == 25
    assert restored.bytes_per_transition == replay.bytes_per_transition
    for _ in range(2):  # before and after the same further adds (an episode continues)
        a = replay.sample(64, np.random.default_rng(5))
        b = restored.sample(64, np.random.default_rng(5))
        for x, y in zip(a[:5], b[:5], strict=True):
            assert torch.equal(x, y)
        assert_stored(a, transitions)
        fill(replay, transitions[-10:]), fill(restored, transitions[-10:])
    assert_stored(restored.sample(64, np.random.default_rng(6)), transitions, set(range(57, 82)))


def test_state_dict_mismatches_raise() -> None:
    replay = FrameStackReplay((9, 8, 8), 2, capacity=25, frame_stack=3)
    fill(replay, rollout([4], 3))
    state = replay.state_dict()
    with pytest.raises(ValueError, match="capacity 25 != 26"):
        FrameStackReplay((9, 8, 8), 2, capacity=26, frame_stack=3).load_state_dict(state)
    with pytest.raises(ValueError, match=r"\(3, 8, 8\), not 3 of shape \(3, 4, 4\)"):
        FrameStackReplay((9, 4, 4), 2, capacity=25, frame_stack=3).load_state_dict(state)
    with pytest.raises(ValueError, match="stacks 3 frames .* not 1 of shape"):
        FrameStackReplay((9, 8, 8), 2, capacity=25, frame_stack=1).load_state_dict(state)


def test_errors() -> None:
    with pytest.raises(ValueError, match=r"\(8, 8, 8\).*frame stack 3"):
        FrameStackReplay((8, 8, 8), 2, capacity=10, frame_stack=3)
    with pytest.raises(ValueError, match="capacity must be >= 1"):
        FrameStackReplay((9, 8, 8), 2, capacity=0, frame_stack=3)
    with pytest.raises(ValueError, match="frame stack must be >= 1"):
        FrameStackReplay((9, 8, 8), 2, capacity=10, frame_stack=0)
    replay = FrameStackReplay((9, 8, 8), 2, capacity=10, frame_stack=3)
    with pytest.raises(ValueError, match="empty"):
        replay.sample(1, np.random.default_rng(0))
    good = np.zeros((9, 8, 8), np.uint8)
    with pytest.raises(ValueError, match=r"\(9, 8, 8\), \(6, 8, 8\) != replay's \(9, 8, 8\)"):
        replay.add(good, np.zeros(2), 0.0, np.zeros((6, 8, 8), np.uint8), 1.0)
    with pytest.raises(ValueError, match=r"\(9, 4, 4\), \(9, 8, 8\) != replay's"):
        replay.add(np.zeros((9, 4, 4), np.uint8), np.zeros(2), 0.0, good, 1.0)
    unshifted = good.copy()
    unshifted[0] = 1  # the oldest frame of next_obs must be obs's second
    with pytest.raises(ValueError, match="shifted by one frame"):
        replay.add(good, np.zeros(2), 0.0, unshifted, 1.0)
    assert len(replay) == 0
