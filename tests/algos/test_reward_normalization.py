"""Reward standardisation before SAC (gac.algos.reward_normalization): the EMA statistics
against their closed form, the reward SAC's critic sees, checkpoints and errors."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from gac.algos.gac import GAC
from gac.algos.reward_normalization import RewardStandardizer
from tests.conftest import SAC_SMALL, SCORE, random_replay
from tests.workspaces.imitation_demos import reach_demonstrations


def _agent(**kwargs) -> GAC:
    return GAC([2], 1, reach_demonstrations(1), sac=SAC_SMALL, score=SCORE, **kwargs)


def test_standardizer_tracks_ema_mean_and_variance() -> None:
    gen = torch.Generator().manual_seed(0)
    batches = [torch.randn(64, 1, generator=gen) * (k + 1) + 3.0 for k in range(5)]
    norm = RewardStandardizer(momentum=0.9)
    mean, var = 0.0, 0.0
    for k, batch in enumerate(batches):
        out = norm(batch)
        b_mean, b_var = float(batch.mean()), float(batch.var(unbiased=False))
        mean, var = (
            (b_mean, b_var) if k == 0 else (0.9 * mean + 0.1 * b_mean, 0.9 * var + 0.1 * b_var)
        )
        torch.testing.assert_close(out, (batch - mean) / var**0.5)
    assert norm.mean == pytest.approx(mean) and norm.var == pytest.approx(var)
    first = RewardStandardizer()(batches[0])  # the first batch: zero mean, unit variance
    assert abs(float(first.mean())) < 1e-5 and float(first.std(unbiased=False)) == pytest.approx(
        1.0
    )


def test_constant_reward_is_floored_not_divided_by_zero() -> None:
    out = RewardStandardizer(eps=1e-4)(torch.full((8, 1), 0.7))
    torch.testing.assert_close(out, torch.zeros(8, 1), rtol=0, atol=1e-2)


def test_sac_critic_sees_the_standardized_learned_reward() -> None:
    plain, normed = _agent(), _agent(reward_normalization="standardize")
    batch = random_replay(64).sample(64, np.random.default_rng(0))
    raw = plain.sac.reward(batch)
    seen = normed.sac.reward(batch)  # the first batch sets the statistics
    torch.testing.assert_close(seen, (raw - raw.mean()) / raw.std(unbiased=False))
    assert float(raw.std()) < 0.2 < float(seen.std())  # the sigmoid's small spread, rescaled
    assert plain.reward_normalizer is None


def test_normalizer_state_is_checkpointed() -> None:
    agent = _agent(reward_normalization="standardize", reward_normalization_momentum=0.5)
    replay = random_replay(64)
    for step in range(3):
        agent.update(replay.sample(64, np.random.default_rng(step)), step)
    assert agent.reward_normalizer.count > 0
    other = _agent(reward_normalization="standardize", reward_normalization_momentum=0.5)
    other.load_state_dict(agent.state_dict())
    assert other.reward_normalizer.state_dict() == agent.reward_normalizer.state_dict()


def test_normalization_options_are_checked() -> None:
    with pytest.raises(ValueError, match="reward_normalization must be one of none, standardize"):
        _agent(reward_normalization="minmax")
    with pytest.raises(ValueError, match="momentum"):
        RewardStandardizer(momentum=1.0)
