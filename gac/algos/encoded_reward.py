"""r_theta on raw pixels: the learned reward of an imitation agent that sees images.

From pixels the imitation agents' reward head reads the features of SAC's target encoder
(gac.algos.imitation); `EncodedReward` is that pair as one module of (obs, action), as SAC's
critic, the evaluation's correlations and `reward.pt` (gac.algos.reward_file) see it.
"""

from __future__ import annotations

from typing import Any

from torch import Tensor, nn

from gac.nn.nets import PixelEncoder
from gac.score.networks import RewardMLP


class EncodedReward(nn.Module):
    """r_theta(phi(x), a) on raw pixels x: a pixel encoder phi, then a `RewardMLP` on its
    features; `forward(obs [B, C, H, W], action [B, A]) -> [B]`. Built from `obs_shape` and the
    reward MLP's kwargs (so `reward.pt` can rebuild it), or with `of` as a view of existing
    networks (no copy)."""

    def __init__(self, obs_shape: list[int], reward: dict[str, Any]) -> None:
        super().__init__()
        self.encoder = PixelEncoder(tuple(int(n) for n in obs_shape))
        self.reward = RewardMLP(**reward)

    @classmethod
    def of(cls, encoder: nn.Module, reward: nn.Module) -> EncodedReward:
        """A view of `encoder` and `reward` (their parameters, not copies)."""
        view = cls.__new__(cls)
        nn.Module.__init__(view)
        view.encoder, view.reward = encoder, reward
        return view

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        return self.reward(self.encoder(obs), action)
