"""Standardising a learned reward before SAC sees it: r' = (r - mu) / sigma.

A learned-reward agent may hand SAC `(r_theta - mu) / sigma` instead of `r_theta`, with
(mu, sigma^2) exponential moving averages of the batch mean and variance of the rewards the
critic scores. On the Table 2 tasks the sigmoid reward of GAC spreads by ~0.25 over states around
a mean of ~0.5 (docs/imitation.md): the critic's targets are ~50 (0.5 / (1 - gamma)) with the
differences between behaviours a few percent of that. Standardising removes the constant, which
changes no optimal policy of a task that never terminates (every DMC task here ends only at its
time limit, bootstrapped through), and rescales the spread to one, which under SAC's
auto-tuned temperature moves the temperature rather than the policy.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor

from gac.errors import SettingError

NORMALIZATIONS = ("none", "standardize")


class RewardStandardizer:
    """EMA estimates of a reward's mean and variance, applied as `(r - mu) / sigma`.

    Args:
        momentum: weight of the old estimate per batch (0.99: a ~100-batch memory).
        eps: floor of sigma.
    The first batch sets the estimates; each later `__call__` updates them, then standardises.
    """

    def __init__(self, momentum: float = 0.99, eps: float = 1e-4) -> None:
        if not 0.0 <= momentum < 1.0:
            raise SettingError(f"reward normalization momentum must be in [0, 1); got {momentum}")
        self.momentum = float(momentum)
        self.eps = float(eps)
        self.mean = 0.0
        self.var = 1.0
        self.count = 0

    def __call__(self, reward: Tensor) -> Tensor:
        """Update the estimates from the batch `reward [B, 1]`, return it standardised."""
        with torch.no_grad():
            batch_mean = float(reward.mean())
            batch_var = float(reward.var(unbiased=False)) if reward.numel() > 1 else 0.0
            if self.count == 0:
                self.mean, self.var = batch_mean, batch_var
            else:
                m = self.momentum
                self.mean = m * self.mean + (1 - m) * batch_mean
                self.var = m * self.var + (1 - m) * batch_var
            self.count += 1
            return (reward - self.mean) / max(self.var**0.5, self.eps)

    def state_dict(self) -> dict[str, Any]:
        return {"mean": self.mean, "var": self.var, "count": self.count}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.mean, self.var = float(state["mean"]), float(state["var"])
        self.count = int(state["count"])
