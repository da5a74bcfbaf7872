"""The adversarial base of DAC and AIRL: a discriminator trained against the SAC learner.

`AdversarialImitation.update_reward` is one step of the binary cross-entropy between expert
demonstrations (label 1) and replay samples of the learner (label 0), plus an optional
gradient penalty at random interpolates; a subclass only says what the discriminator logit is
(`logits`) and which reward SAC maximises (`policy_reward`). The pattern of the imitation
library's `AdversarialTrainer` (Gleave et al., 2022), on SAC instead of PPO.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor

from gac.algos.imitation import LearnedRewardImitation
from gac.data.batches import TransitionBatch
from gac.errors import SettingError
from gac.nn.losses import discriminator_loss, interpolation_penalty


class AdversarialImitation(LearnedRewardImitation):
    """Discriminator `D = sigmoid(logits(batch))` against the learner (see module doc).

    Args (besides `LearnedRewardImitation`'s): gradient_penalty: the coefficient of the
    WGAN-GP term on (x, a) interpolates (0 disables it).
    """

    name = "adversarial"

    def __init__(self, *args: Any, gradient_penalty: float = 0.0, **kwargs: Any) -> None:
        if gradient_penalty < 0:
            raise SettingError(f"gradient_penalty must be >= 0; got {gradient_penalty}")
        self.gradient_penalty = float(gradient_penalty)
        super().__init__(*args, **kwargs)

    def logits(self, batch: TransitionBatch, feats: TransitionBatch | None = None) -> Tensor:
        """Discriminator logit `[B, 1]`, positive for expert-like transitions, of `batch` as
        observed and as the networks read it (`feats`, default `featurize(batch)`; the same from
        states)."""
        raise NotImplementedError

    def penalty_logits(self, obs_action: Tensor) -> Tensor:
        """Logit `[B, 1]` of interpolated `[x, a]` rows `[B, D + A]` for the gradient penalty."""
        return self.reward_net.net(obs_action)

    def penalty(self, expert: TransitionBatch, learner: TransitionBatch) -> Tensor:
        """Gradient penalty at `eps * expert + (1 - eps) * learner`, eps ~ U(0, 1) per sample
        (of featurized batches: interpolates of what the discriminator reads)."""
        e = torch.cat([expert.obs, expert.action], dim=-1)
        lrn = torch.cat([learner.obs, learner.action], dim=-1)
        return interpolation_penalty(self.penalty_logits, e, lrn, self.generator)

    def update_reward(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        """One Adam step on BCE(expert=1, learner=0) (+ gradient_penalty x GP), on randomly
        shifted images from pixels."""
        expert = self.expert_batch_for(batch)
        expert_feats, learner_feats = self.featurize(expert, True), self.featurize(batch, True)
        expert_logits = self.logits(expert, expert_feats)
        learner_logits = self.logits(batch, learner_feats)
        loss = discriminator_loss(expert_logits, learner_logits)
        metrics = {}
        if self.gradient_penalty > 0:
            gp = self.penalty(expert_feats, learner_feats)
            loss = loss + self.gradient_penalty * gp
            metrics["train/gradient_penalty"] = float(gp.detach())
        self.reward_opt.zero_grad(set_to_none=True)
        loss.backward()
        self.reward_opt.step()
        metrics.update(
            {
                "train/discriminator_loss": float(loss.detach()),
                "train/expert_accuracy": float((expert_logits > 0).float().mean()),
                "train/learner_accuracy": float((learner_logits < 0).float().mean()),
            }
        )
        return metrics

    def extra_state(self) -> dict[str, Any]:
        return {"generator": self.generator.get_state()}

    def load_extra_state(self, state: dict[str, Any]) -> None:
        self.generator.set_state(state["generator"])
