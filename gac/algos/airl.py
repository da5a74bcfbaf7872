"""Adversarial IRL (Fu et al., 2018) on the shared SAC learner.

The discriminator is `D = exp f / (exp f + pi(a|x))` with `f(x, a, x') = g(x, a) + gamma h(x')
- h(x)`: `g` is the learned reward (`reward_net`, what transfer reuses, saved as `reward.pt`)
and `h` a shaping potential. Its logit is `f - log pi(a|x)` with pi the current SAC policy
(held fixed in the discriminator step). SAC maximises `f(x, a, x')`: AIRL's policy reward is
`log D - log(1 - D) = f - log pi`, and SAC's entropy bonus supplies the `-log pi` term (with
SAC's learned temperature alpha instead of 1). The time limit is not a terminal (continuation
1), so `gamma h(x')` is kept at every replay transition.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor, nn

from gac.algos.adversarial import AdversarialImitation
from gac.algos.imitation import policy_log_prob
from gac.data.batches import TransitionBatch
from gac.nn.losses import airl_f, airl_logit
from gac.nn.nets import mlp


class AIRL(AdversarialImitation):
    """AIRL over SAC. Args as `AdversarialImitation` plus `shaping_hidden_dim` and
    `shaping_hidden_depth` of the potential h(x): [D] -> hidden -> 1."""

    name = "airl"

    def __init__(
        self,
        *args: Any,
        shaping_hidden_dim: int = 64,
        shaping_hidden_depth: int = 1,
        **kwargs: Any,
    ) -> None:
        self.shaping_sizes = (int(shaping_hidden_dim), int(shaping_hidden_depth))
        super().__init__(*args, **kwargs)

    def build(self, seed: int) -> None:
        hidden_dim, hidden_depth = self.shaping_sizes
        self.shaping_net: nn.Module = mlp(self.feature_dim, hidden_dim, 1, hidden_depth).to(
            self.device
        )

    def reward_parameters(self) -> list[nn.Parameter]:
        return [*self.reward_net.parameters(), *self.shaping_net.parameters()]

    def f(self, obs: Tensor, action: Tensor, next_obs: Tensor, discount: Tensor) -> Tensor:
        """f(x, a, x') `[B, 1]` of featurized observations; `discount` = gamma x continuation
        `[B, 1]`."""
        g = self.reward_net(obs, action).unsqueeze(-1)
        return airl_f(g, self.shaping_net(obs), self.shaping_net(next_obs), discount)

    def logits(self, batch: TransitionBatch, feats: TransitionBatch | None = None) -> Tensor:
        """f - log pi(a|x) `[B, 1]`, the policy's log-density (of the observed batch) held fixed."""
        feats = self.featurize(batch) if feats is None else feats
        with torch.no_grad():
            log_pi = policy_log_prob(self.sac, batch.obs, batch.action)
        f = self.f(feats.obs, feats.action, feats.next_obs, self.sac.gamma * feats.discount)
        return airl_logit(f, log_pi)

    def policy_reward(self, obs: Tensor, action: Tensor, next_obs: Tensor) -> Tensor:
        """f(x, a, x') `[B, 1]` with continuation 1 (see module doc), no grad."""
        with torch.no_grad():
            gamma = torch.full_like(action[:, :1], self.sac.gamma)
            return self.f(self.features(obs), action, self.features(next_obs), gamma)

    def extra_state(self) -> dict[str, Any]:
        return {**super().extra_state(), "shaping": self.shaping_net.state_dict()}

    def load_extra_state(self, state: dict[str, Any]) -> None:
        super().load_extra_state(state)
        self.shaping_net.load_state_dict(state["shaping"])
