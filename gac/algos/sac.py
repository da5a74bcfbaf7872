"""Soft Actor-Critic (Haarnoja et al., 2018), the RL step every later algorithm reuses.

Tanh-squashed Gaussian actor, double-Q critic with a Polyak-averaged target network and a
learnable temperature alpha (or a fixed one: `learn_temperature=False`), as in pytorch_sac
(Yarats & Kostrikov, 2020) which the paper builds on. The paper's Algorithm 3 line "RL: one
policy update step" is `SAC.update`.

The reward in the critic target comes from `reward_fn(obs, action, next_obs) -> [B, 1]`; by
default it is the batch's environment reward. An imitation/IRL algorithm wraps a `SAC` and sets
`reward_fn` to its learned reward. Pixel observations `(C, H, W)` go through a `PixelEncoder`
trained by the critic loss (the actor sees detached features), each update on randomly
shifted images when `augment_pad > 0` (DrQ: obs and next_obs shifted independently, the
actor on the critic's shifted obs; `gac.nn.augment`); state observations `(D,)` are used as
they are.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from gac.algos.agent import Agent
from gac.data.batches import TransitionBatch
from gac.errors import SettingError
from gac.nn.augment import random_shift
from gac.nn.nets import Actor, DoubleQ, PixelEncoder, adam

RewardFn = Callable[[torch.Tensor, torch.Tensor, torch.Tensor], torch.Tensor]


def squashed_gaussian_sample(
    mu: torch.Tensor, log_std: torch.Tensor, generator: torch.Generator | None = None
) -> tuple[torch.Tensor, torch.Tensor]:
    """Reparameterised `a = tanh(mu + std * eps)` and `log pi(a|x)` `[B, 1]` (SAC paper, App. C).

    log pi(a|x) = log N(u; mu, std) - sum_i log(1 - tanh(u_i)^2), with the stable form
    log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)).
    """
    eps = torch.randn(mu.shape, generator=generator, device=mu.device, dtype=mu.dtype)
    u = mu + log_std.exp() * eps
    action = torch.tanh(u)
    log_normal = -0.5 * eps.pow(2) - log_std - 0.5 * math.log(2.0 * math.pi)
    log_jacobian = 2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))
    log_prob = (log_normal - log_jacobian).sum(dim=-1, keepdim=True)
    return action, log_prob


def soft_q_target(
    reward: torch.Tensor,
    discount: torch.Tensor,
    gamma: float,
    next_q1: torch.Tensor,
    next_q2: torch.Tensor,
    next_log_prob: torch.Tensor,
    alpha: torch.Tensor,
) -> torch.Tensor:
    """Soft Bellman target `r + gamma * d * (min(Q1', Q2') - alpha log pi(a'|x'))`, all `[B, 1]`.

    `d` is the env's continuation flag: 1 at time limits (bootstrap), 0 at true terminals.
    """
    next_v = torch.min(next_q1, next_q2) - alpha * next_log_prob
    return reward + gamma * discount * next_v


class SAC(Agent):
    """SAC learner with plain typed arguments; see the module docstring.

    `obs_shape` is `(D,)` (states) or `(C, H, W)` (pixels). Randomness (initial weights, action
    noise) comes from `seed` only, so two agents with the same seed act identically.
    """

    name = "sac"

    def __init__(
        self,
        obs_shape: tuple[int, ...] | list[int],
        action_dim: int,
        hidden_dim: int = 256,
        hidden_depth: int = 2,
        lr: float = 3e-4,
        init_temperature: float = 0.1,
        learn_temperature: bool = True,
        tau: float = 0.005,
        target_update_every_steps: int = 2,
        actor_update_every_steps: int = 1,
        discount: float = 0.99,
        log_std_bounds: tuple[float, float] | list[float] = (-5.0, 2.0),
        augment_pad: int = 0,
        device: str | torch.device = "cpu",
        seed: int = 0,
        reward_fn: RewardFn | None = None,
    ) -> None:
        self.obs_shape = tuple(int(n) for n in obs_shape)
        if augment_pad < 0 or (augment_pad > 0 and len(self.obs_shape) != 3):
            raise SettingError(
                f"augment_pad must be 0, or > 0 for pixel observations; got {augment_pad} for "
                f"obs_shape {self.obs_shape}"
            )
        self.augment_pad = int(augment_pad)
        self.action_dim = int(action_dim)
        self.device = torch.device(device)
        self.tau = float(tau)
        self.gamma = float(discount)
        self.target_update_every_steps = int(target_update_every_steps)
        self.actor_update_every_steps = int(actor_update_every_steps)
        self.last_actor_metrics: dict[str, float] = {}  # repeated on steps without an actor step
        self.target_entropy = -float(self.action_dim)
        self.reward_fn = reward_fn
        self.learn_temperature = bool(learn_temperature)

        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            if len(self.obs_shape) == 3:
                self.encoder: nn.Module = PixelEncoder(self.obs_shape)
                feature_dim = self.encoder.feature_dim
            elif len(self.obs_shape) == 1:
                self.encoder = nn.Identity()
                feature_dim = self.obs_shape[0]
            else:
                raise SettingError(f"obs_shape must be (D,) or (C, H, W), got {self.obs_shape}")
            self.actor = Actor(
                feature_dim, self.action_dim, hidden_dim, hidden_depth, tuple(log_std_bounds)
            )
            self.critic = DoubleQ(feature_dim, self.action_dim, hidden_dim, hidden_depth)
        self.encoder.to(self.device)
        self.actor.to(self.device)
        self.critic.to(self.device)
        self.encoder_target = copy.deepcopy(self.encoder).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.log_alpha = torch.tensor(
            math.log(init_temperature), device=self.device, requires_grad=True
        )

        self.actor_opt = adam(self.actor.parameters(), lr, self.device)
        self.critic_opt = adam(
            [*self.encoder.parameters(), *self.critic.parameters()], lr, self.device
        )
        self.alpha_opt = adam([self.log_alpha], lr, self.device)
        self.generator = torch.Generator(device=self.device)
        self.generator.manual_seed(seed)

    @property
    def alpha(self) -> torch.Tensor:
        return self.log_alpha.exp()

    def act(self, obs: np.ndarray, eval_mode: bool) -> np.ndarray:
        """Action `[A]` for one observation: tanh(mean) if `eval_mode`, else a policy sample."""
        with torch.no_grad():
            obs_t = torch.as_tensor(obs, device=self.device).float().unsqueeze(0)
            mu, log_std = self.actor(self.encoder(obs_t))
            if eval_mode:
                action = torch.tanh(mu)
            else:
                action, _ = squashed_gaussian_sample(mu, log_std, self.generator)
        return action[0].cpu().numpy()

    def reward(self, batch: TransitionBatch) -> torch.Tensor:
        """The reward `[B, 1]` used in the critic target: `reward_fn` or the env's reward."""
        if self.reward_fn is None:
            return batch.reward
        reward = self.reward_fn(batch.obs, batch.action, batch.next_obs)
        if reward.shape != batch.reward.shape:
            raise ValueError(f"reward_fn returned shape {tuple(reward.shape)}, expected [B, 1]")
        return reward

    def critic_loss(self, batch: TransitionBatch) -> tuple[torch.Tensor, dict[str, float]]:
        """Sum of the two Q-networks' squared soft Bellman errors (critic gradients only)."""
        with torch.no_grad():
            reward = self.reward(batch)
            next_features = self.encoder(batch.next_obs)
            next_mu, next_log_std = self.actor(next_features)
            next_action, next_log_prob = squashed_gaussian_sample(
                next_mu, next_log_std, self.generator
            )
            next_q1, next_q2 = self.critic_target(self.encoder_target(batch.next_obs), next_action)
            target_q = soft_q_target(
                reward, batch.discount, self.gamma, next_q1, next_q2, next_log_prob, self.alpha
            )
        q1, q2 = self.critic(self.encoder(batch.obs), batch.action)
        loss = F.mse_loss(q1, target_q) + F.mse_loss(q2, target_q)
        metrics = {
            "train/critic_loss": float(loss.detach()),
            "train/q1": float(q1.detach().mean()),
            "train/target_q": float(target_q.mean()),
            "train/batch_reward": float(reward.mean()),
        }
        return loss, metrics

    def update_critic(self, batch: TransitionBatch) -> dict[str, float]:
        """One Adam step on the critic (and pixel encoder)."""
        loss, metrics = self.critic_loss(batch)
        self.critic_opt.zero_grad(set_to_none=True)
        loss.backward()
        self.critic_opt.step()
        return metrics

    def update_actor_and_temperature(self, obs: torch.Tensor) -> dict[str, float]:
        """One step on the actor, `E[alpha log pi(a|x) - min Q(x, a)]`, then on alpha.

        Temperature loss `E[-alpha (log pi(a|x) + target_entropy)]`, target entropy `-A`; with
        `learn_temperature=False` it is logged and alpha stays at `init_temperature`.
        """
        features = self.encoder(obs).detach()
        mu, log_std = self.actor(features)
        action, log_prob = squashed_gaussian_sample(mu, log_std, self.generator)
        self.critic.requires_grad_(False)  # gradients flow to the action, not the critic
        q1, q2 = self.critic(features, action)
        self.critic.requires_grad_(True)
        actor_loss = (self.alpha.detach() * log_prob - torch.min(q1, q2)).mean()
        self.actor_opt.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.actor_opt.step()

        alpha_loss = (self.alpha * (-log_prob.detach() - self.target_entropy)).mean()
        if self.learn_temperature:
            self.alpha_opt.zero_grad(set_to_none=True)
            alpha_loss.backward()
            self.alpha_opt.step()
        return {
            "train/actor_loss": float(actor_loss.detach()),
            "train/alpha_loss": float(alpha_loss.detach()),
            "train/alpha": float(self.alpha.detach()),
            "train/entropy": float(-log_prob.detach().mean()),
        }

    def update_target(self) -> None:
        """Polyak averaging `theta' <- (1 - tau) theta' + tau theta` of critic and encoder."""
        with torch.no_grad():
            for net, target in (
                (self.critic, self.critic_target),
                (self.encoder, self.encoder_target),
            ):
                for p, p_target in zip(net.parameters(), target.parameters(), strict=True):
                    p_target.lerp_(p, self.tau)

    def augment(self, batch: TransitionBatch) -> TransitionBatch:
        """The batch with obs and next_obs randomly shifted (independently), if `augment_pad`."""
        if not self.augment_pad:
            return batch
        return batch._replace(
            obs=random_shift(batch.obs, self.augment_pad, self.generator),
            next_obs=random_shift(batch.next_obs, self.augment_pad, self.generator),
        )

    def update(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        """One SAC step at env step `step`: critic, then actor/alpha and target on their cadence
        (on a randomly shifted batch when `augment_pad`)."""
        batch = self.augment(batch)
        metrics = self.update_critic(batch)
        if step % self.actor_update_every_steps == 0:
            self.last_actor_metrics = self.update_actor_and_temperature(batch.obs)
        metrics.update(self.last_actor_metrics)  # so a periodic log always sees them
        if step % self.target_update_every_steps == 0:
            self.update_target()
        return metrics

    def state_dict(self) -> dict[str, Any]:
        """Networks, optimizers, temperature and the action-noise generator state."""
        return {
            "encoder": self.encoder.state_dict(),
            "encoder_target": self.encoder_target.state_dict(),
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "log_alpha": self.log_alpha.detach().clone(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "alpha_opt": self.alpha_opt.state_dict(),
            "generator": self.generator.get_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a `state_dict()` (raises on mismatched network shapes)."""
        self.encoder.load_state_dict(state["encoder"])
        self.encoder_target.load_state_dict(state["encoder_target"])
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.critic_target.load_state_dict(state["critic_target"])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.alpha_opt.load_state_dict(state["alpha_opt"])
        self.generator.set_state(state["generator"])
