"""Network builders shared by every algorithm: MLPs, a twin-Q head, SAC's Gaussian actor (the
policy of SAC, BC, DIRECT and the shipped experts), a pixel encoder, and their Adam."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import torch
from torch import Tensor, nn


def adam(
    params: Iterable[Tensor], lr: float, device: torch.device | str = "cpu"
) -> torch.optim.Adam:
    """Adam over `params`, fused (one kernel over all tensors) on CPU and CUDA: the same update
    as the default loop, several times cheaper for many or large tensors
    (bench/results/score.md)."""
    fused = torch.device(device).type in ("cpu", "cuda")
    return torch.optim.Adam(params, lr=lr, fused=fused)


def weight_init(module: nn.Module) -> None:
    """Orthogonal weights and zero biases for linear and conv layers (pytorch_sac / drqv2)."""
    if isinstance(module, nn.Linear):
        nn.init.orthogonal_(module.weight.data)
        if module.bias is not None:
            module.bias.data.fill_(0.0)
    elif isinstance(module, nn.Conv2d):
        nn.init.orthogonal_(module.weight.data, nn.init.calculate_gain("relu"))
        if module.bias is not None:
            module.bias.data.fill_(0.0)


def mlp(
    input_dim: int,
    hidden_dim: int,
    output_dim: int,
    hidden_depth: int,
    activation: type[nn.Module] = nn.ReLU,
    output_activation: type[nn.Module] | None = None,
) -> nn.Sequential:
    """`hidden_depth` hidden layers of width `hidden_dim`: maps `[B, input_dim] -> [B, output_dim]`.

    `hidden_depth=0` is a single linear layer. Weights are initialised by `weight_init`.
    """
    if hidden_depth < 0:
        raise ValueError(f"hidden_depth must be >= 0, got {hidden_depth}")
    layers: list[nn.Module] = []
    dim = input_dim
    for _ in range(hidden_depth):
        layers += [nn.Linear(dim, hidden_dim), activation()]
        dim = hidden_dim
    layers.append(nn.Linear(dim, output_dim))
    if output_activation is not None:
        layers.append(output_activation())
    net = nn.Sequential(*layers)
    net.apply(weight_init)
    return net


class DoubleQ(nn.Module):
    """Two independent Q-networks `Q_1, Q_2(x, a)`, each `[B, F] x [B, A] -> [B, 1]`."""

    def __init__(self, feature_dim: int, action_dim: int, hidden_dim: int, hidden_depth: int):
        super().__init__()
        self.q1 = mlp(feature_dim + action_dim, hidden_dim, 1, hidden_depth)
        self.q2 = mlp(feature_dim + action_dim, hidden_dim, 1, hidden_depth)

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        obs_action = torch.cat([obs, action], dim=-1)
        return self.q1(obs_action), self.q2(obs_action)


class Actor(nn.Module):
    """Gaussian policy head: features `[B, F]` -> mean `[B, A]` and log-std `[B, A]`.

    The log-std is squashed by tanh into `log_std_bounds` (pytorch_sac), which keeps the entropy
    bounded without clipping gradients away.
    """

    def __init__(
        self,
        feature_dim: int,
        action_dim: int,
        hidden_dim: int,
        hidden_depth: int,
        log_std_bounds: tuple[float, float],
    ) -> None:
        super().__init__()
        self.log_std_bounds = (float(log_std_bounds[0]), float(log_std_bounds[1]))
        self.trunk = mlp(feature_dim, hidden_dim, 2 * action_dim, hidden_depth)

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mu, log_std = self.trunk(features).chunk(2, dim=-1)
        lo, hi = self.log_std_bounds
        log_std = lo + 0.5 * (hi - lo) * (torch.tanh(log_std) + 1.0)
        return mu, log_std


def mean_action(actor: Actor, obs: np.ndarray, device: torch.device | str = "cpu") -> np.ndarray:
    """tanh(mu(x)) `[A]` for one state observation: a SAC actor acting deterministically."""
    with torch.no_grad():
        mu, _ = actor(torch.as_tensor(obs, device=device).float().unsqueeze(0))
    return torch.tanh(mu)[0].cpu().numpy()


class PixelEncoder(nn.Module):
    """Conv encoder (drqv2's four 3x3 layers) then Linear + LayerNorm + tanh (SAC-AE/DrQ).

    Maps uint8-valued `obs[B, C, 84, 84]` (cast to float, not rescaled) to `[B, feature_dim]`.
    """

    def __init__(self, obs_shape: tuple[int, ...], feature_dim: int = 50) -> None:
        super().__init__()
        if len(obs_shape) != 3:
            raise ValueError(f"PixelEncoder expects (C, H, W) observations, got {obs_shape}")
        self.convnet = nn.Sequential(
            nn.Conv2d(obs_shape[0], 32, 3, stride=2),
            nn.ReLU(),
            nn.Conv2d(32, 32, 3, stride=1),
            nn.ReLU(),
            nn.Conv2d(32, 32, 3, stride=1),
            nn.ReLU(),
            nn.Conv2d(32, 32, 3, stride=1),
            nn.ReLU(),
        )
        with torch.no_grad():
            conv_dim = int(self.convnet(torch.zeros(1, *obs_shape)).numel())
        self.feature_dim = int(feature_dim)
        self.projection = nn.Sequential(
            nn.Linear(conv_dim, self.feature_dim), nn.LayerNorm(self.feature_dim), nn.Tanh()
        )
        self.apply(weight_init)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        h = self.convnet(obs / 255.0 - 0.5)
        return self.projection(h.flatten(start_dim=1))
