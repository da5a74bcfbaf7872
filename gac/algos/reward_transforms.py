"""What a re-optimisation may do to a frozen reward before SAC maximises it (issue 39's
diagnostics, `algo=transfer`): combine several frozen rewards into one (`RewardEnsemble`: their
mean or their minimum), follow a source's reward snapshots as its game went (`RunningMeanReward`:
at step t the mean of the snapshots saved by step t), and rescale it by a positive affine map
(`AffineReward`), which leaves the reward's ordering of behaviours unchanged and moves only its
size against SAC's entropy.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise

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


class RunningMeanReward(nn.Module):
    """r_t(x, a) = mean of the frozen snapshots saved at source steps <= t `[B]` (the first
    snapshot alone before its step): the running time-average of the game's rewards, the
    reward no-regret IRL would hand a learner at step t of the source's game. `set_step(t)`
    moves the clock (`active`, a buffer, so a checkpoint keeps it); after the last snapshot's
    step it is their whole mean (`RewardEnsemble`'s "mean")."""

    def __init__(self, members: Sequence[nn.Module], steps: Sequence[int]) -> None:
        super().__init__()
        if len(members) != len(steps) or not members:
            raise UserError(
                f"a running mean needs one step per snapshot; got {len(members)} snapshots "
                f"and {len(steps)} steps"
            )
        if any(b <= a for a, b in pairwise(steps)):
            raise UserError(f"the snapshots' steps must increase; got {list(steps)}")
        dims = {(int(m.obs_dim), int(m.action_dim)) for m in members}
        if len(dims) != 1:
            raise UserError(f"the snapshots disagree on (obs, action) dims: {dims}")
        self.members = nn.ModuleList(members)
        self.steps = [int(step) for step in steps]
        self.obs_dim, self.action_dim = dims.pop()
        self.register_buffer("active", torch.tensor(1, dtype=torch.long))

    def set_step(self, step: int) -> None:
        """Average the snapshots saved at steps <= `step` (at least the first)."""
        self.active.fill_(max(1, sum(s <= step for s in self.steps)))

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        members = self.members[: int(self.active)]
        return torch.stack([m(obs, action) for m in members]).mean(0)
