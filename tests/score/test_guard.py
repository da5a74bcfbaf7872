"""The Q-gradient guard (gac.score.guard): a g_psi blow-up skips the reward steps it would
corrupt, is counted, stays out of the running medians, and ends the run once it persists; and in
GAC a skipped reward step leaves theta untouched."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from gac.algos.gac import GAC
from gac.errors import DivergenceError, SettingError
from gac.score.guard import QGradientGuard
from tests.conftest import SAC_SMALL, SCORE, random_replay
from tests.workspaces.imitation_demos import reach_demonstrations


def feed(guard: QGradientGuard, steps: int, loss: float = 1.0, norm: float = 10.0, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        guard.observe(loss * (1 + 0.1 * rng.random()), norm * (1 + 0.1 * rng.random()))


def test_a_steady_regression_is_never_refused() -> None:
    guard = QGradientGuard(factor=20, patience=3, window=200, min_history=50)
    for step in range(100):
        feed(guard, 20, seed=step)
        assert guard.allow_reward_step(step * 20)
    assert guard.skipped == 0 and 1.0 <= guard.last_ratio < 1.2


def test_a_spike_skips_one_reward_step_and_stays_out_of_the_median() -> None:
    guard = QGradientGuard(factor=20, patience=3, window=200, min_history=50)
    feed(guard, 100)
    assert guard.allow_reward_step(100)
    median = float(np.median(guard.history["q_gradient_loss"]))
    feed(guard, 19)
    guard.observe(5000.0, 10.0)  # one Eq. 4 step blows up: the next reward step is skipped
    assert not guard.allow_reward_step(120)
    assert guard.metrics()["train/reward_steps_skipped"] == 1.0
    assert guard.metrics()["train/q_gradient_guard_ratio"] > 1000
    assert float(np.median(guard.history["q_gradient_loss"])) == median
    assert max(guard.history["q_gradient_loss"]) < 2.0  # the spike was not accepted
    feed(guard, 20)
    assert guard.allow_reward_step(140) and guard.in_a_row == 0


def test_a_target_norm_blow_up_alone_is_caught() -> None:
    guard = QGradientGuard(factor=20, patience=5, window=200, min_history=50)
    feed(guard, 100)
    guard.allow_reward_step(100)
    guard.observe(1.0, 39_391.0)  # wk_reset60k_s1's target norm at its blow-up
    assert not guard.allow_reward_step(101)


def test_a_persistent_blow_up_ends_the_run_with_a_one_line_reason() -> None:
    guard = QGradientGuard(factor=20, patience=3, window=200, min_history=50)
    feed(guard, 100)
    guard.allow_reward_step(100)
    for k in range(2):
        feed(guard, 20, loss=37_455.0)
        assert not guard.allow_reward_step(120 + 20 * k)
    feed(guard, 20, loss=37_455.0)
    with pytest.raises(DivergenceError) as info:
        guard.allow_reward_step(160)
    message = str(info.value)
    assert "\n" not in message and info.value.step == 160
    assert "q_gradient_loss" in message and "3 reward steps in a row" in message
    assert info.value.value > 37_455.0


def test_factor_none_only_watches() -> None:
    guard = QGradientGuard(factor=None, window=200, min_history=50)
    feed(guard, 100)
    guard.allow_reward_step(100)
    feed(guard, 20, loss=1e6)
    assert guard.allow_reward_step(120) and guard.last_ratio > 1e5 and guard.skipped == 0


def test_nothing_is_judged_before_min_history() -> None:
    guard = QGradientGuard(factor=2, patience=1, window=200, min_history=50)
    guard.observe(1.0, 1.0)
    guard.observe(1e9, 1.0)
    assert guard.allow_reward_step(2)


def test_state_round_trips() -> None:
    guard = QGradientGuard(factor=20, patience=3, window=200, min_history=50)
    feed(guard, 100)
    guard.allow_reward_step(100)
    feed(guard, 20, loss=1e5)
    guard.allow_reward_step(120)
    other = QGradientGuard(factor=20, patience=3, window=200, min_history=50)
    other.load_state_dict(guard.state_dict())
    assert other.skipped == guard.skipped == 1 and other.in_a_row == 1
    assert list(other.history["q_gradient_loss"]) == list(guard.history["q_gradient_loss"])


@pytest.mark.parametrize(
    "kwargs", [{"factor": 1.0}, {"patience": 0}, {"window": 10, "min_history": 20}]
)
def test_bad_settings_are_refused(kwargs) -> None:
    with pytest.raises(SettingError, match="score.guard"):
        QGradientGuard(**kwargs)


def test_gac_skips_the_reward_step_while_g_is_blown_up() -> None:
    guard = {"factor": 20.0, "patience": 2, "window": 100, "min_history": 10}
    agent = GAC([2], 1, reach_demonstrations(2), sac=SAC_SMALL, score={**SCORE, "guard": guard})
    batch = random_replay(64).sample(64, np.random.default_rng(0))
    for step in range(20):
        agent.update_models(batch, step)
    assert agent.update_reward(batch, 20)["train/reward_steps_skipped"] == 0.0
    agent.guard.observe(1e6, 1.0)  # as if the last Eq. 4 step blew up
    before = torch.nn.utils.parameters_to_vector(agent.reward_net.parameters()).detach().clone()
    metrics = agent.update_reward(batch, 40)
    after = torch.nn.utils.parameters_to_vector(agent.reward_net.parameters()).detach()
    assert torch.equal(before, after) and metrics["train/reward_steps_skipped"] == 1.0
    agent.guard.observe(1e6, 1.0)
    with pytest.raises(DivergenceError, match="Q-gradient guard"):
        agent.update_reward(batch, 60)
    restored = GAC([2], 1, reach_demonstrations(2), sac=SAC_SMALL, score={**SCORE, "guard": guard})
    restored.load_extra_state(agent.extra_state())
    assert restored.guard.skipped == 2
