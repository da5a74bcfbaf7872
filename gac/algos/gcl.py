"""Guided Cost Learning (Finn et al., 2016) on the shared SAC learner: Eq. 8 by Monte Carlo.

Each reward step estimates Theorem 2's gradient in its occupancy form (Eq. 8),
E_expert[grad r_theta(x, a)] - E_{p_theta}[grad r_theta(x, a)], with per-sample reward gradients
on a demonstration batch and on a replay batch of the learner. Replay samples come from older
policies, so the second expectation is importance-weighted: self-normalised weights
w_i ~ exp(r_theta(x_i, a_i)) / pi_phi(a_i|x_i), GCL's exp(reward) / q with the current SAC policy
standing in for the sampling density q (the replay stores no behaviour log-densities; a
state-action version of GCL's trajectory weights). The step shares `maxent_irl_direction` and
`ascend_reward` with GAC, which estimates the same two expectations by learned Q-gradients.
"""

from __future__ import annotations

import torch

from gac.algos.imitation import LearnedRewardImitation, policy_log_prob
from gac.data.batches import TransitionBatch
from gac.nn.losses import maxent_irl_direction, self_normalized_weights
from gac.score.reward_grad import per_sample_reward_grad


class GCL(LearnedRewardImitation):
    """GCL over SAC; arguments as `LearnedRewardImitation`."""

    name = "gcl"

    def update_reward(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        """One optimizer step up the importance-weighted Eq. 8 estimate."""
        expert = self.expert_batch_for(batch)
        expert_x, learner_x = self.features(expert.obs, True), self.features(batch.obs, True)
        expert_grad = per_sample_reward_grad(self.reward_net, expert_x, expert.action)
        learner_grad = per_sample_reward_grad(self.reward_net, learner_x, batch.action)
        with torch.no_grad():
            learner_reward = self.reward_net(learner_x, batch.action)
            log_pi = policy_log_prob(self.sac, batch.obs, batch.action).squeeze(-1)
            weights = self_normalized_weights(learner_reward - log_pi)
            expert_reward = self.reward_net(expert_x, expert.action)
        direction = maxent_irl_direction(expert_grad, learner_grad, weights)
        self.ascend_reward(direction)
        return {
            "train/reward_expert": float(expert_reward.mean()),
            "train/reward_learner": float(learner_reward.mean()),
            "train/importance_ess": float(1.0 / weights.pow(2).sum()),
            "train/reward_step_norm": float(direction.norm()),
        }
