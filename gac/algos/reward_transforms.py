"""What a re-optimisation may do to a frozen reward before SAC maximises it (issue 39's
diagnostics, `algo=transfer`): combine several frozen rewards into one (`RewardEnsemble`: their
mean or their minimum) and rescale it by a positive affine map (`AffineReward`), which leaves
the reward's ordering of behaviours unchanged and moves only its size against SAC's entropy.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn

from gac.errors import UserError

COMBINES = ("mean", "min")


class RewardEnsemble(nn.Module):
    """r(x, a) = mean_k r_k(x, a) or min_k r_k(x, a) over frozen rewards `[B]`."""

    def __init__(self, members: Sequence[nn.Module], combine: str = "mean") -> None:
        super().__init__()
        if combine not in COMBINES:
            raise UserError(f"reward_ensemble_combine must be one of {COMBINES}; got {combine!r}")
        if len(members) < 2:
            raise UserError(f"a reward ensemble needs at least 2 rewards; got {len(members)}")
        dims = {(int(m.obs_dim), int(m.action_dim)) for m in members}
        if len(dims) != 1:
            raise UserError(f"the ensemble's rewards disagree on (obs, action) dims: {dims}")
        self.members = nn.ModuleList(members)
        self.combine = combine
        self.obs_dim, self.action_dim = dims.pop()

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        values = torch.stack([m(obs, action) for m in self.members])
        return values.mean(0) if self.combine == "mean" else values.min(0).values


class AffineReward(nn.Module):
    """r'(x, a) = scale * r(x, a) + shift with scale > 0 `[B]`."""

    def __init__(self, reward: nn.Module, scale: float = 1.0, shift: float = 0.0) -> None:
        super().__init__()
        if not float(scale) > 0:
            raise UserError(f"reward_scale must be > 0 (a positive affine map); got {scale}")
        self.reward, self.scale, self.shift = reward, float(scale), float(shift)
        self.obs_dim, self.action_dim = reward.obs_dim, reward.action_dim

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        return self.scale * self.reward(obs, action) + self.shift
