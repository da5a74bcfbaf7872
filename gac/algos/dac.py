"""Discriminator Actor-Critic (Kostrikov et al., 2019), off-policy on the shared SAC learner.

The discriminator `D(x, a) = sigmoid(d(x, a))` (an MLP on [x, a], linear output) separates
demonstrations from replay samples with a gradient penalty (coefficient 10, DAC Sec. 4.3 after
Gulrajani et al., 2017); SAC maximises `log D - log(1 - D) = d(x, a)`. DAC's absorbing state is
not needed here: every Table 2 task ends only at its fixed 1000-step time limit, which the
Workspace stores with continuation 1 (the critic bootstraps through it), so there is no
terminal whose value the reward could bias.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor

from gac.algos.adversarial import AdversarialImitation
from gac.data.batches import TransitionBatch
from gac.errors import SettingError


class DAC(AdversarialImitation):
    """DAC over SAC; arguments as `AdversarialImitation` (gradient_penalty defaults to 10)."""

    name = "dac"

    def __init__(self, *args: Any, gradient_penalty: float = 10.0, **kwargs: Any) -> None:
        if kwargs.pop("reward_sigmoid", False):
            raise SettingError("DAC's discriminator outputs a logit: reward_sigmoid must be false")
        super().__init__(*args, gradient_penalty=gradient_penalty, reward_sigmoid=False, **kwargs)

    def logits(self, batch: TransitionBatch, feats: TransitionBatch | None = None) -> Tensor:
        """d(x, a) `[B, 1]`."""
        feats = self.featurize(batch) if feats is None else feats
        return self.reward_net(feats.obs, feats.action).unsqueeze(-1)

    def policy_reward(self, obs: Tensor, action: Tensor, next_obs: Tensor) -> Tensor:
        """log D - log(1 - D) = d(x, a) `[B, 1]` (DAC's reward), no grad."""
        with torch.no_grad():
            return self.reward_net(self.features(obs), action).unsqueeze(-1)
