"""Monte Carlo Q-gradients along trajectories: a check on the learned ones.

Along one trajectory (x_0, a_0, x_1, ...) of a policy, the Monte Carlo Q-gradient at step t is
G_t = sum_{k >= t} gamma^(k - t) grad_theta r(x_k, a_k): an unbiased sample of the Q-gradient
g(x_t, a_t) that score-learning (Eq. 4) estimates by bootstrapping, exact for a deterministic
policy in a deterministic environment. `direction_agreement` compares the learned Eq. 7 direction
g_E(x0, a0) - g_L(x0~, a0~) with its Monte Carlo counterpart: a cosine near 1 says the reward step
goes where MaxEnt IRL (Theorem 2) says it should.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from gac.score.reward_grad import GradMethod, per_sample_reward_grad


def monte_carlo_q_gradients(
    reward_net: nn.Module, obs: Tensor, action: Tensor, gamma: float, method: GradMethod = "auto"
) -> Tensor:
    """G_t for every step of one trajectory (obs `[T, D]`, action `[T, A]`): `[T, P]`.

    The sum stops at the trajectory's end (a time limit of T steps truncates it: gamma^T of it).
    """
    if obs.shape[0] != action.shape[0] or obs.shape[0] == 0:
        raise ValueError(
            f"need T >= 1 matching rows; got obs {tuple(obs.shape)}, action {tuple(action.shape)}"
        )
    grads = per_sample_reward_grad(reward_net, obs, action, method).double()
    out = torch.empty_like(grads)
    running = torch.zeros_like(grads[0])
    for t in range(grads.shape[0] - 1, -1, -1):
        running = grads[t] + gamma * running
        out[t] = running
    return out


def discounted_grad_sum(
    reward_net: nn.Module, obs: Tensor, action: Tensor, gamma: float, method: GradMethod = "auto"
) -> Tensor:
    """G_0 = sum_t gamma^t grad_theta r(x_t, a_t) of one trajectory: `[P]` (float64)."""
    grads = per_sample_reward_grad(reward_net, obs, action, method).double()
    weights = gamma ** torch.arange(grads.shape[0], dtype=grads.dtype, device=grads.device)
    return weights @ grads


def _cosine(a: Tensor, b: Tensor) -> float:
    return float(torch.nn.functional.cosine_similarity(a.double(), b.double(), dim=0))


def _relative_error(estimate: Tensor, truth: Tensor) -> float:
    return float(
        (estimate.double() - truth.double()).norm() / truth.double().norm().clamp_min(1e-12)
    )


def direction_agreement(
    learned_expert: Tensor, learned_learner: Tensor, mc_expert: Tensor, mc_learner: Tensor
) -> dict[str, float]:
    """How the learned Eq. 7 direction (g_E - g_L, each `[P]`, means over start states) matches
    the Monte Carlo one: cosine, relative errors of each side, and the two directions' norms."""
    learned, mc = learned_expert - learned_learner, mc_expert - mc_learner
    return {
        "direction_cosine": _cosine(learned, mc),
        "direction_relative_error": _relative_error(learned, mc),
        "expert_relative_error": _relative_error(learned_expert, mc_expert),
        "learner_relative_error": _relative_error(learned_learner, mc_learner),
        "expert_cosine": _cosine(learned_expert, mc_expert),
        "learner_cosine": _cosine(learned_learner, mc_learner),
        "mc_direction_norm": float(mc.norm()),
        "learned_direction_norm": float(learned.norm()),
    }
