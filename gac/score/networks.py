"""Networks for score-learning (Sec. 4): Q-gradient g_psi, Bellman score s_omega, a reward MLP.

g_psi, s_omega: X x A -> R^{dim theta} (Sec. 4, first paragraph). Inputs are concatenated
`[obs, action(, indicator one-hot)]`; discrete actions are passed as one-hot vectors. The MLPs
come from the shared builder `gac.nn.nets.mlp` (orthogonal init, zero biases).
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from gac.nn.nets import mlp


def _check_inputs(obs: Tensor, action: Tensor, obs_dim: int, action_dim: int) -> None:
    if obs.ndim != 2 or obs.shape[1] != obs_dim:
        raise ValueError(f"obs must be [B, {obs_dim}]; got {tuple(obs.shape)}")
    if action.ndim != 2 or action.shape != (obs.shape[0], action_dim):
        raise ValueError(
            f"action must be [{obs.shape[0]}, {action_dim}]; got {tuple(action.shape)}"
        )


class RewardMLP(nn.Module):
    """r_theta(x, a) = sigmoid(MLP([x, a])) (the DMC reward of Sec. 5.2: obs+action -> 64 -> 1).

    Implements gac.score.reward_grad.SequentialReward, so its per-sample gradient has a closed
    form. forward: obs `[B, obs_dim]`, action `[B, action_dim]` -> reward `[B]`.
    `sigmoid=False` leaves the output linear. `state_only=True` reads the state alone,
    r_theta(x) = sigmoid(MLP(x)) (the action is checked and ignored): a reward that can explain
    the demonstrations only by where they go, not by which actions they take (AIRL's
    state-only reward for transfer across dynamics).
    """

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        hidden_dim: int = 64,
        hidden_depth: int = 1,
        activation: type[nn.Module] = nn.ReLU,
        sigmoid: bool = True,
        state_only: bool = False,
    ) -> None:
        super().__init__()
        self.obs_dim, self.action_dim = obs_dim, action_dim
        self.state_only = bool(state_only)
        self.net = mlp(
            obs_dim + (0 if self.state_only else action_dim),
            hidden_dim,
            1,
            hidden_depth,
            activation=activation,
            output_activation=nn.Sigmoid if sigmoid else None,
        )

    def inputs(self, obs: Tensor, action: Tensor) -> Tensor:
        """The MLP input `[B, obs_dim + action_dim]` (state-only: `[B, obs_dim]`)."""
        _check_inputs(obs, action, self.obs_dim, self.action_dim)
        return obs if self.state_only else torch.cat([obs, action], dim=-1)

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        return self.net(self.inputs(obs, action)).squeeze(-1)

    def logit(self, inputs: Tensor) -> Tensor:
        """The output before the sigmoid (the output itself without one) of MLP inputs
        `[B, F]` (`inputs(obs, action)`): `[B, 1]`."""
        last = self.net[-1]
        return self.net[:-1](inputs) if isinstance(last, nn.Sigmoid) else self.net(inputs)


class QGradientNet(nn.Module):
    """g_psi(x, a) ~ grad_theta Q(x, a) in R^{dim theta} (Eq. 4).

    With `num_indicators > 0` the network also takes an integer id (e.g. 0 = learner,
    1 = expert), one-hot encoded and appended to the input, so one network holds several
    Q-gradients. forward: obs `[B, obs_dim]`, action `[B, action_dim]`, indicator int or
    `[B]` long -> `[B, param_dim]`. `zero_init_output` starts from g = 0 (Theorem 1: any start
    converges), so the first Eq. 4 targets are grad r itself rather than a random offset in
    each of the dim theta outputs.
    """

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        param_dim: int,
        hidden_dim: int = 1024,
        hidden_depth: int = 2,
        num_indicators: int = 0,
        zero_init_output: bool = True,
    ) -> None:
        super().__init__()
        if num_indicators < 0:
            raise ValueError(f"num_indicators must be >= 0; got {num_indicators}")
        if param_dim <= 0:
            raise ValueError(f"param_dim (dim theta) must be positive; got {param_dim}")
        self.obs_dim, self.action_dim, self.param_dim = obs_dim, action_dim, param_dim
        self.num_indicators = num_indicators
        in_dim = obs_dim + action_dim + num_indicators
        self.net = mlp(in_dim, hidden_dim, param_dim, hidden_depth)
        if zero_init_output:
            nn.init.zeros_(self.net[-1].weight)

    def forward(self, obs: Tensor, action: Tensor, indicator: int | Tensor | None = None) -> Tensor:
        _check_inputs(obs, action, self.obs_dim, self.action_dim)
        parts = [obs, action]
        if self.num_indicators:
            if indicator is None:
                raise ValueError("this QGradientNet has indicators; pass indicator=<int or [B]>")
            ids = torch.as_tensor(indicator, device=obs.device, dtype=torch.long)
            if ids.ndim == 0:
                ids = ids.expand(obs.shape[0])
            if ids.shape != (obs.shape[0],) or ids.min() < 0 or ids.max() >= self.num_indicators:
                raise ValueError(
                    f"indicator must hold ids in [0, {self.num_indicators}) with shape [B]"
                )
            parts.append(nn.functional.one_hot(ids, self.num_indicators).to(obs.dtype))
        elif indicator is not None:
            raise ValueError("this QGradientNet was built with num_indicators=0")
        return self.net(torch.cat(parts, dim=-1))


class ScoreNet(nn.Module):
    """s_omega(x, a) ~ grad_theta log pi(a|x) in R^{dim theta} (Eq. 5).

    forward: obs `[B, obs_dim]`, action `[B, action_dim]` -> `[B, param_dim]`.
    """

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        param_dim: int,
        hidden_dim: int = 1024,
        hidden_depth: int = 2,
        zero_init_output: bool = True,
    ) -> None:
        super().__init__()
        self.obs_dim, self.action_dim, self.param_dim = obs_dim, action_dim, param_dim
        self.net = mlp(obs_dim + action_dim, hidden_dim, param_dim, hidden_depth)
        if zero_init_output:
            nn.init.zeros_(self.net[-1].weight)

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        _check_inputs(obs, action, self.obs_dim, self.action_dim)
        return self.net(torch.cat([obs, action], dim=-1))
