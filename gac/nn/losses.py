"""Losses of the imitation algorithms (BC, DAC, AIRL, GCL, GAC) as small functions.

Each cites the paper it comes from. Shapes: `B` samples, `A` action dims, `P = dim theta`
(the flat reward-parameter order of `gac.score.reward_grad`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import torch
import torch.nn.functional as F
from torch import Tensor

# |a| is clipped to 1 - ACTION_EPS before atanh: a deterministic expert's tanh(mean) can round
# to exactly +-1 in float32, where the squashed-Gaussian density is undefined.
ACTION_EPS = 1e-4


def squashed_gaussian_log_prob(mu: Tensor, log_std: Tensor, action: Tensor) -> Tensor:
    """log pi(a|x) `[B, 1]` of given actions `[B, A]` in [-1, 1] under a = tanh(u), u ~ N(mu, std).

    log pi(a|x) = log N(atanh a; mu, std) - sum_i log(1 - a_i^2) (SAC, Haarnoja et al. 2018,
    App. C), with |a| clipped to `1 - ACTION_EPS`.
    """
    if mu.shape != action.shape or log_std.shape != action.shape:
        raise ValueError(
            f"mu {tuple(mu.shape)}, log_std {tuple(log_std.shape)} and action "
            f"{tuple(action.shape)} must all be [B, A]"
        )
    a = action.clamp(-1.0 + ACTION_EPS, 1.0 - ACTION_EPS)
    u = torch.atanh(a)
    z = (u - mu) * torch.exp(-log_std)
    log_normal = -0.5 * z.pow(2) - log_std - 0.5 * math.log(2.0 * math.pi)
    log_jacobian = torch.log1p(-a.pow(2))
    return (log_normal - log_jacobian).sum(dim=-1, keepdim=True)


def bc_loss(log_prob: Tensor) -> Tensor:
    """Behavioural cloning (Pomerleau, 1991) as maximum likelihood: -mean log pi(a_E|x_E)."""
    return -log_prob.mean()


def discriminator_loss(expert_logits: Tensor, learner_logits: Tensor) -> Tensor:
    """Binary cross-entropy of D = sigmoid(logit), expert labelled 1, learner 0 (GAIL/DAC/AIRL).

    Both `[B, 1]`; the two halves are averaged separately then added, so unequal batch sizes
    weigh the two classes equally.
    """
    expert = F.binary_cross_entropy_with_logits(expert_logits, torch.ones_like(expert_logits))
    learner = F.binary_cross_entropy_with_logits(learner_logits, torch.zeros_like(learner_logits))
    return expert + learner


def gradient_penalty(inputs: Tensor, logits: Tensor) -> Tensor:
    """WGAN-GP penalty mean (||d logit / d input||_2 - 1)^2 (Gulrajani et al., 2017; DAC Eq. 4).

    `inputs [B, F]` must require grad and `logits [B, 1]` be computed from them (the caller
    interpolates expert and learner samples). The penalty is differentiable (create_graph).
    """
    (grad,) = torch.autograd.grad(logits.sum(), inputs, create_graph=True)
    return (grad.norm(dim=-1) - 1.0).pow(2).mean()


def interpolation_penalty(
    logit_of: Callable[[Tensor], Tensor],
    expert_rows: Tensor,
    learner_rows: Tensor,
    generator: torch.Generator,
) -> Tensor:
    """`gradient_penalty` of `logit_of` at eps * expert + (1 - eps) * learner rows `[B, F]`,
    eps ~ U(0, 1) per row drawn from `generator` (the first min(B_E, B_L) rows of each)."""
    n = min(expert_rows.shape[0], learner_rows.shape[0])
    eps = torch.rand(n, 1, generator=generator, device=expert_rows.device)
    mixed = (eps * expert_rows[:n] + (1.0 - eps) * learner_rows[:n]).requires_grad_(True)
    return gradient_penalty(mixed, logit_of(mixed))


def airl_logit(f: Tensor, log_pi: Tensor) -> Tensor:
    """AIRL discriminator logit (Fu et al., 2018, Eq. 3): D = exp f / (exp f + pi), so
    logit D = f(x, a, x') - log pi(a|x). Both `[B, 1]`."""
    return f - log_pi


def airl_f(g: Tensor, h: Tensor, next_h: Tensor, discount: Tensor) -> Tensor:
    """f(x, a, x') = g(x, a) + gamma h(x') - h(x) (Fu et al., 2018, Sec. 5); all `[B, 1]`.

    `discount` is gamma times the continuation flag, so a true terminal drops h(x').
    """
    return g + discount * next_h - h


def self_normalized_weights(log_weights: Tensor) -> Tensor:
    """Importance weights w_i = exp(l_i) / sum_j exp(l_j) `[B]` from log-weights `[B]` (GCL)."""
    if log_weights.ndim != 1:
        raise ValueError(f"log_weights must be [B]; got {tuple(log_weights.shape)}")
    return torch.softmax(log_weights, dim=0)


def maxent_irl_direction(expert_grad: Tensor, learner_grad: Tensor, weights: Tensor | None = None):
    """The MaxEnt IRL ascent direction of Theorem 2, estimated from per-sample gradients.

    `expert_grad [B_E, P]`, `learner_grad [B_L, P]` -> `[P]`:
    mean_i expert_grad_i - sum_j w_j learner_grad_j (w uniform when None).
    With grad_theta r at sampled state-actions this is Eq. 8 (GCL, with importance weights);
    with Q-gradients g at initial state-actions it is Eq. 7 (GAC).
    """
    if expert_grad.ndim != 2 or learner_grad.ndim != 2:
        raise ValueError("expert_grad and learner_grad must be [B, P]")
    if expert_grad.shape[1] != learner_grad.shape[1]:
        raise ValueError(
            f"expert_grad has P={expert_grad.shape[1]}, learner_grad P={learner_grad.shape[1]}"
        )
    if weights is None:
        learner = learner_grad.mean(dim=0)
    else:
        if weights.shape != (learner_grad.shape[0],):
            raise ValueError(f"weights must be [{learner_grad.shape[0]}]; got {weights.shape}")
        learner = weights @ learner_grad
    return expert_grad.mean(dim=0) - learner
