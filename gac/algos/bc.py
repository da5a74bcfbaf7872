"""Behavioural cloning (Pomerleau, 1991): maximum likelihood of the demonstrations' actions.

A standalone agent: SAC's tanh-Gaussian actor trained on demonstration batches only, by
`bc_loss` (the negative log-likelihood of the expert's actions, `squashed_gaussian_log_prob`).
It needs no environment reward and ignores the replay batch the Workspace hands to `update`;
it still acts in the env, so the Workspace evaluates it like every other agent (the env steps
of a BC run buy nothing but evaluation, so `num_steps` is its number of gradient steps plus
the Workspace's `seed_steps`).

From pixels `(C, H, W)` the actor reads a `PixelEncoder` (SAC's) trained with it by the same
loss, on randomly shifted demonstration images when `augment_pad > 0` (`gac.nn.augment`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from gac.algos.agent import Agent
from gac.algos.sac import squashed_gaussian_sample
from gac.data.batches import TransitionBatch
from gac.data.demos import Demonstrations
from gac.errors import SettingError
from gac.nn.augment import random_shift
from gac.nn.losses import bc_loss, squashed_gaussian_log_prob
from gac.nn.nets import Actor, PixelEncoder


class BC(Agent):
    """Tanh-Gaussian policy fit to demonstrations.

    Args:
        obs_shape: `(D,)` or `(C, H, W)`; action_dim: A; demonstrations: the expert's
            transitions.
        hidden_dim, hidden_depth, log_std_bounds: the actor (as SAC's).
        augment_pad: random-shift padding of pixel demonstrations (0: none).
        lr: Adam step size; batch_size: demonstration transitions per step.
        device, seed: torch device; seed of the weights, demo sampling and action noise.
    """

    name = "bc"

    def __init__(
        self,
        obs_shape: tuple[int, ...] | list[int],
        action_dim: int,
        demonstrations: Demonstrations,
        hidden_dim: int = 256,
        hidden_depth: int = 2,
        log_std_bounds: tuple[float, float] | list[float] = (-5.0, 2.0),
        lr: float = 3e-4,
        batch_size: int = 256,
        augment_pad: int = 0,
        device: str | torch.device = "cpu",
        seed: int = 0,
    ) -> None:
        if not isinstance(demonstrations, Demonstrations):
            raise SettingError("bc needs Demonstrations (pass demos=<file>)")
        if batch_size < 1 or lr <= 0:
            raise SettingError(f"need batch_size >= 1 and lr > 0; got {batch_size}, {lr}")
        shape = tuple(int(n) for n in obs_shape)
        if len(shape) not in (1, 3):
            raise SettingError(f"obs_shape must be (D,) or (C, H, W); got {shape}")
        if augment_pad < 0 or (augment_pad > 0 and len(shape) != 3):
            raise SettingError(f"augment_pad must be 0, or > 0 for pixels; got {augment_pad}")
        if tuple(demonstrations.obs.shape[1:]) != shape:
            raise SettingError(
                f"demonstrations have obs {tuple(demonstrations.obs.shape[1:])}, env has {shape}"
            )
        self.device = torch.device(device)
        self.demos = demonstrations
        self.batch_size = int(batch_size)
        self.augment_pad = int(augment_pad)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            self.encoder: torch.nn.Module = (
                PixelEncoder(shape) if len(shape) == 3 else torch.nn.Identity()
            )
            feature_dim = self.encoder.feature_dim if len(shape) == 3 else shape[0]
            self.actor = Actor(
                feature_dim, int(action_dim), hidden_dim, hidden_depth, tuple(log_std_bounds)
            )
        self.encoder.to(self.device)
        self.actor.to(self.device)
        self.actor_opt = torch.optim.Adam(
            [*self.encoder.parameters(), *self.actor.parameters()], lr=lr
        )
        self.rng = np.random.default_rng(seed + 1)
        self.generator = torch.Generator(device=self.device)
        self.generator.manual_seed(seed)

    def act(self, obs: np.ndarray, eval_mode: bool) -> np.ndarray:
        """tanh(mean) if `eval_mode`, else a policy sample; `[A]`."""
        with torch.no_grad():
            obs_t = torch.as_tensor(obs, device=self.device).float()[None]
            mu, log_std = self.actor(self.encoder(obs_t))
            if eval_mode:
                return torch.tanh(mu)[0].cpu().numpy()
            action, _ = squashed_gaussian_sample(mu, log_std, self.generator)
        return action[0].cpu().numpy()

    def loss(self, expert: TransitionBatch) -> torch.Tensor:
        """-mean log pi(a_E|x_E) on a demonstration batch (as observed: shift it first)."""
        mu, log_std = self.actor(self.encoder(expert.obs))
        return bc_loss(squashed_gaussian_log_prob(mu, log_std, expert.action))

    def update(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        """One Adam step on a fresh demonstration batch (the replay `batch` is not used)."""
        expert = self.demos.sample(self.batch_size, self.rng, self.device)
        if self.augment_pad:
            expert = expert._replace(obs=random_shift(expert.obs, self.augment_pad, self.generator))
        loss = self.loss(expert)
        self.actor_opt.zero_grad(set_to_none=True)
        loss.backward()
        self.actor_opt.step()
        with torch.no_grad():
            mse = (torch.tanh(self.actor(self.encoder(expert.obs))[0]) - expert.action).pow(2)
            mse = mse.mean()
        return {"train/bc_loss": float(loss.detach()), "train/bc_action_mse": float(mse)}

    def state_dict(self) -> dict[str, Any]:
        return {
            "encoder": self.encoder.state_dict(),
            "actor": self.actor.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "rng": self.rng.bit_generator.state,
            "generator": self.generator.get_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.encoder.load_state_dict(state.get("encoder", {}))
        self.actor.load_state_dict(state["actor"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.rng.bit_generator.state = state["rng"]
        self.generator.set_state(state["generator"])
