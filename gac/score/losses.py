"""The regression targets and losses of score-learning (Algorithm 2, Eqs. 4 and 5)."""

from __future__ import annotations

import torch
from torch import Tensor, nn


def q_gradient_target(reward_grad: Tensor, next_g: Tensor, discount: Tensor) -> Tensor:
    """Eq. 4 target: grad_theta r_theta(x, a) + gamma * bar g_psi(x', a').

    Args:
        reward_grad: `[B, P]`; next_g: `[B, P]`, target network at (x', a') (or its expectation
            over a' ~ pi); discount: gamma * continuation, `[B]`, `[B, 1]` or a float.
    Returns:
        `[B, P]` (no gradient flows through it when `next_g` comes from the target network).
    """
    if reward_grad.shape != next_g.shape:
        raise ValueError(f"reward_grad {tuple(reward_grad.shape)} != next_g {tuple(next_g.shape)}")
    discount = torch.as_tensor(discount, dtype=next_g.dtype, device=next_g.device)
    if discount.ndim == 1:
        discount = discount.unsqueeze(-1)
    if discount.ndim > 0 and discount.shape != (next_g.shape[0], 1):
        raise ValueError(f"discount must be a float, [B] or [B, 1]; got {tuple(discount.shape)}")
    return reward_grad + discount * next_g


def expected_over_actions(values: Tensor, probs: Tensor) -> Tensor:
    """E_{a ~ pi(.|x)}[f(x, a)] = sum_a pi(a|x) f(x, a).

    values `[B, A, P]`, probs `[B, A]` -> `[B, P]`.
    """
    if values.shape[:2] != probs.shape:
        raise ValueError(f"values {tuple(values.shape)} and probs {tuple(probs.shape)} disagree")
    return torch.einsum("ba,bap->bp", probs, values)


def q_gradient_loss(g: Tensor, target: Tensor) -> Tensor:
    """Eq. 4 loss: (target - g_psi(x, a))^2, averaged over the batch and the P dims of theta.

    The average over P (instead of a sum) is a constant rescaling, so step sizes do not have
    to shrink with dim theta under Adam-like optimizers.
    """
    if g.shape != target.shape:
        raise ValueError(f"g {tuple(g.shape)} != target {tuple(target.shape)}")
    return torch.nn.functional.mse_loss(g, target.detach())


def score_target(g_xa: Tensor, g_xa_contrast: Tensor) -> Tensor:
    """Eq. 5 target (Eq. 3 with g_psi): g_psi(x, a) - g_psi(x, a'), a' ~ pi(.|x).

    `g_xa_contrast` may be a single sample a' or the exact E_{a'~pi}[g_psi(x, a')]; both `[B, P]`.
    """
    if g_xa.shape != g_xa_contrast.shape:
        raise ValueError(f"g_xa {tuple(g_xa.shape)} != g_xa_contrast {tuple(g_xa_contrast.shape)}")
    return g_xa - g_xa_contrast


def score_loss(s: Tensor, target: Tensor) -> Tensor:
    """Eq. 5 loss: (target - s_omega(x, a))^2, averaged over the batch and P."""
    if s.shape != target.shape:
        raise ValueError(f"s {tuple(s.shape)} != target {tuple(target.shape)}")
    return (s - target.detach()).pow(2).mean()


@torch.no_grad()
def soft_update(target: nn.Module, source: nn.Module, alpha_g: float) -> None:
    """bar psi <- (1 - alpha_g) bar psi + alpha_g psi (Algorithm 2, Haarnoja et al., 2017)."""
    if not 0.0 <= alpha_g <= 1.0:
        raise ValueError(f"alpha_g must be in [0, 1]; got {alpha_g}")
    target_params = list(target.parameters())
    source_params = list(source.parameters())
    if len(target_params) != len(source_params):
        raise ValueError("target and source networks have different parameter lists")
    torch._foreach_lerp_(target_params, source_params, alpha_g)
