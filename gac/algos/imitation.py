"""Learned-reward imitation over SAC: the base of DAC, AIRL, GCL and GAC.

`LearnedRewardImitation` holds the SAC learner (its replay is the Workspace's), the expert
demonstrations and their sampler, a learned reward network with one Adam optimizer, and swaps
SAC's `reward_fn` for the learned reward. Its `update` is the shared skeleton:

    update_models(batch, step)              every step (GAC: the two Q-gradient networks)
    update_reward(batch, step)              every `reward_update_every_steps` steps
    sac.update(batch, step)                 one SAC step on the learned reward

Subclasses implement `update_reward` and `policy_reward` (the reward SAC maximises, `[B, 1]`),
and may override `update_models`, `reward_lr_at` (the reward's step size at a step) and
`make_reward_optimizer`; GAC's own schedule, reward standardisation and SAC restarts live in
gac.algos.gac. The learned reward network (`self.reward_net`) is saved in `state_dict()` and,
with its constructor arguments, by `save_reward(path)` as `reward.pt` (gac.algos.reward_file).

Pixel observations `(C, H, W)`: the learned networks (r_theta, AIRL's h, GAC's g_psi) read
`features(x)`, the detached output of SAC's *target* pixel encoder (trained by SAC's critic,
Polyak-averaged, so the reward's input moves slowly), randomly shifted in the reward's own
training steps (`augment=True`, pad `sac.augment_pad`) and not when SAC's critic scores its
(already shifted) batch. Detaching keeps dim theta that of a small head (GAC's Q-gradients are
`[dim theta]`: 3.4k for a 64-unit head on 50 features, against ~10^6 with the encoder's
weights in theta) and keeps the reward's steps from moving the critic's encoder. From states,
`features` is the identity.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from gac.algos.agent import Agent
from gac.algos.encoded_reward import EncodedReward
from gac.algos.reward_file import save_reward_file
from gac.algos.sac import SAC, squashed_gaussian_sample
from gac.data.batches import TransitionBatch
from gac.data.demos import Demonstrations
from gac.errors import SettingError
from gac.nn.augment import random_shift
from gac.nn.losses import squashed_gaussian_log_prob
from gac.score.networks import RewardMLP


def make_sac(
    obs_shape: tuple[int, ...] | list[int],
    action_dim: int,
    sac: Mapping[str, Any],
    device: str | torch.device,
    seed: int,
) -> SAC:
    """The shared RL learner from the `sac:` mapping of an algo config (SAC's keyword args)."""
    kwargs = dict(sac)
    for key in ("obs_shape", "action_dim", "device", "seed", "reward_fn"):
        if key in kwargs:
            raise SettingError(f"pass {key!r} to the imitation agent, not inside `sac:`")
    if "log_std_bounds" in kwargs:
        kwargs["log_std_bounds"] = tuple(float(v) for v in kwargs["log_std_bounds"])
    return SAC(obs_shape, action_dim, device=device, seed=seed, **kwargs)


def policy_log_prob(sac: SAC, obs: Tensor, action: Tensor) -> Tensor:
    """log pi_phi(a|x) `[B, 1]` of given actions under SAC's current tanh-Gaussian policy."""
    mu, log_std = sac.actor(sac.encoder(obs))
    return squashed_gaussian_log_prob(mu, log_std, action)


def reward_for_critic(reward_net: nn.Module, obs: Tensor, action: Tensor) -> Tensor:
    """r(x, a) `[B, 1]` without grad: a learned reward as SAC's critic target sees it."""
    with torch.no_grad():
        return reward_net(obs, action).unsqueeze(-1)


def policy_sample(sac: SAC, obs: Tensor) -> Tensor:
    """a ~ pi_phi(.|x) `[B, A]` (no grad), drawn with SAC's own generator."""
    with torch.no_grad():
        mu, log_std = sac.actor(sac.encoder(obs))
        action, _ = squashed_gaussian_sample(mu, log_std, sac.generator)
    return action


def check_state_observations(obs_shape: tuple[int, ...] | list[int], algo: str) -> int:
    """The observation dim D of `(D,)` states; raises ValueError for pixels (not supported)."""
    shape = tuple(int(n) for n in obs_shape)
    if len(shape) != 1:
        raise SettingError(
            f"{algo} works on state observations (D,); got obs_shape {shape} (reward transfer "
            "is defined between state tasks)"
        )
    return shape[0]


class LearnedRewardImitation(Agent):
    """SAC on a learned reward `r_theta`, trained from expert demonstrations (see module doc).

    Args:
        obs_shape: `(D,)` state observations; action_dim: A.
        demonstrations: the expert's transitions (`Demonstrations`, from `demos=<file>`).
        sac: SAC's keyword arguments (hidden sizes, lr, temperature, ...).
        reward_hidden_dim, reward_hidden_depth, reward_sigmoid: the reward MLP
            ([x, a] -> hidden -> 1, sigmoid output as the paper's authors);
        reward_state_only: the MLP reads x alone (`RewardMLP(state_only=True)`: r_theta(x)).
        reward_lr: Adam step size of the reward; reward_update_every_steps: N_theta.
        expert_batch_size: demonstration transitions per reward step (None: the replay batch's).
        device, seed: torch device; one seed for networks, SAC's noise and demo sampling.
    """

    name = "imitation"

    def __init__(
        self,
        obs_shape: tuple[int, ...] | list[int],
        action_dim: int,
        demonstrations: Demonstrations,
        sac: Mapping[str, Any],
        reward_hidden_dim: int = 64,
        reward_hidden_depth: int = 1,
        reward_sigmoid: bool = True,
        reward_state_only: bool = False,
        reward_lr: float = 3e-4,
        reward_update_every_steps: int = 1,
        expert_batch_size: int | None = None,
        device: str | torch.device = "cpu",
        seed: int = 0,
    ) -> None:
        if not isinstance(demonstrations, Demonstrations):
            raise SettingError(
                f"{self.name} needs Demonstrations (pass demos=<file>); got "
                f"{type(demonstrations).__name__}"
            )
        if reward_update_every_steps < 1:
            raise SettingError(
                f"reward_update_every_steps must be >= 1; got {reward_update_every_steps}"
            )
        if reward_lr <= 0:
            raise SettingError(f"reward_lr must be positive; got {reward_lr}")
        self.reward_lr = float(reward_lr)
        self.num_updates = 0
        self.obs_shape = tuple(int(n) for n in obs_shape)
        if len(self.obs_shape) not in (1, 3):
            raise SettingError(f"obs_shape must be (D,) or (C, H, W); got {self.obs_shape}")
        self.from_pixels = len(self.obs_shape) == 3
        self.action_dim = int(action_dim)
        if tuple(demonstrations.obs.shape[1:]) != self.obs_shape:
            raise SettingError(
                f"demonstrations have obs {tuple(demonstrations.obs.shape[1:])}, env has "
                f"{self.obs_shape}"
            )
        self.device = torch.device(device)
        self.demos = demonstrations
        self.reward_update_every_steps = int(reward_update_every_steps)
        self.expert_batch_size = None if expert_batch_size is None else int(expert_batch_size)
        self.sac_kwargs, self.seed = dict(sac), int(seed)  # what SAC is built from
        self.sac = make_sac(obs_shape, action_dim, sac, self.device, seed)
        # what the learned networks read: the state, or the pixel encoder's features
        self.feature_dim = self.sac.encoder.feature_dim if self.from_pixels else self.obs_shape[0]
        self.sac.reward_fn = self.policy_reward
        self.rng = np.random.default_rng(seed + 1)  # demo sampling, apart from the Workspace's
        self.generator = torch.Generator(device=self.device)  # gradient-penalty interpolates
        self.generator.manual_seed(seed + 3)
        self.reward_kwargs = {
            "obs_dim": self.feature_dim,
            "action_dim": self.action_dim,
            "hidden_dim": int(reward_hidden_dim),
            "hidden_depth": int(reward_hidden_depth),
            "sigmoid": bool(reward_sigmoid),
        }
        if reward_state_only:  # (absent when false: the reward files of before read the same)
            self.reward_kwargs["state_only"] = True
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed + 2)
            self.reward_net = RewardMLP(**self.reward_kwargs).to(self.device)
            self.build(seed)
        self.reward_opt = self.make_reward_optimizer(reward_lr)
        self.last_reward_metrics: dict[str, float] = {}

    # ----- hooks for subclasses ---------------------------------------------------------------
    def build(self, seed: int) -> None:
        """Create extra networks (inside the seeded RNG scope of `__init__`)."""

    def reward_parameters(self) -> list[nn.Parameter]:
        """Parameters the reward optimizer steps (AIRL adds its shaping network h)."""
        return list(self.reward_net.parameters())

    def make_reward_optimizer(self, lr: float) -> torch.optim.Optimizer:
        """The reward's one optimizer over `reward_parameters()`: Adam (GAC may take SGD)."""
        return torch.optim.Adam(self.reward_parameters(), lr=lr)

    def reward_lr_at(self, step: int) -> float:
        """The reward's step size at env step `step`, 0 for none (GAC: its schedule)."""
        return self.reward_lr

    def policy_reward(self, obs: Tensor, action: Tensor, next_obs: Tensor) -> Tensor:
        """The reward `[B, 1]` SAC maximises (default: r_theta(x, a), no grad)."""
        return reward_for_critic(self.reward_net, self.features(obs), action)

    def update_models(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        """Per-step updates besides SAC and the reward (none by default)."""
        return {}

    def update_reward(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        raise NotImplementedError

    # ----- shared pieces ----------------------------------------------------------------------
    def features(self, obs: Tensor, augment: bool = False) -> Tensor:
        """What the learned networks read of `obs`: the state `[B, D]` itself, or (pixels) the
        detached target-encoder features `[B, F]`, of randomly shifted images if `augment`."""
        if not self.from_pixels:
            return obs
        if augment:
            obs = random_shift(obs, self.sac.augment_pad, self.sac.generator)
        with torch.no_grad():
            return self.sac.encoder_target(obs)

    def featurize(self, batch: TransitionBatch, augment: bool = False) -> TransitionBatch:
        """`batch` with obs and next_obs replaced by their `features` (the batch itself from
        states)."""
        if not self.from_pixels:
            return batch
        return batch._replace(
            obs=self.features(batch.obs, augment), next_obs=self.features(batch.next_obs, augment)
        )

    def learned_reward(self) -> nn.Module:
        """r_theta as a module of (obs, action): the reward net, or (pixels) encoder + head."""
        if self.from_pixels:
            return EncodedReward.of(self.sac.encoder_target, self.reward_net)
        return self.reward_net

    def reference_demonstrations(self) -> Demonstrations:
        return self.demos

    def sample_expert(self, batch_size: int) -> TransitionBatch:
        """`batch_size` demonstration transitions, uniformly with replacement."""
        return self.demos.sample(batch_size, self.rng, self.device)

    def expert_batch_for(self, batch: TransitionBatch) -> TransitionBatch:
        return self.sample_expert(self.expert_batch_size or batch.obs.shape[0])

    def ascend_reward(self, direction: Tensor) -> None:
        """One optimizer step *up* the flat direction `[P]` (gac.score.reward_grad order)."""
        params = list(self.reward_net.parameters())
        if direction.shape != (sum(p.numel() for p in params),):
            raise ValueError(f"direction must be [P]; got {tuple(direction.shape)}")
        self.reward_opt.zero_grad(set_to_none=True)
        offset = 0
        for p in params:
            n = p.numel()
            p.grad = -direction[offset : offset + n].view_as(p).to(p.dtype).clone()
            offset += n
        self.reward_opt.step()

    def act(self, obs: np.ndarray, eval_mode: bool) -> np.ndarray:
        return self.sac.act(obs, eval_mode)

    def update(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        """update_models, then update_reward every N_theta steps (while `reward_lr_at(step)` is
        > 0), then one SAC step."""
        self.num_updates += 1
        metrics = self.update_models(batch, step)
        lr = self.reward_lr_at(step)
        if step % self.reward_update_every_steps == 0 and lr > 0:
            for group in self.reward_opt.param_groups:
                group["lr"] = lr
            self.last_reward_metrics = {**self.update_reward(batch, step), "train/reward_lr": lr}
        metrics.update(self.last_reward_metrics)  # repeated, so the Workspace's log sees them
        metrics.update(self.sac.update(batch, step))
        return metrics

    # ----- saving -----------------------------------------------------------------------------
    def save_reward(self, path: str | Path) -> Path:
        """The learned reward as `reward.pt` (state_dict + constructor arguments); from pixels
        an `EncodedReward` (the target encoder with the head)."""
        if self.from_pixels:
            kwargs = {"obs_shape": list(self.obs_shape), "reward": dict(self.reward_kwargs)}
            return save_reward_file(path, self.learned_reward(), kwargs)
        return save_reward_file(path, self.reward_net, self.reward_kwargs)

    def extra_state(self) -> dict[str, Any]:
        return {}

    def load_extra_state(self, state: dict[str, Any]) -> None:
        pass

    def state_dict(self) -> dict[str, Any]:
        return {
            "sac": self.sac.state_dict(),
            "reward": self.reward_net.state_dict(),
            "reward_kwargs": dict(self.reward_kwargs),
            "reward_opt": self.reward_opt.state_dict(),
            "rng": self.rng.bit_generator.state,
            "generator": self.generator.get_state(),
            "num_updates": self.num_updates,
            **self.extra_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.sac.load_state_dict(state["sac"])
        self.reward_net.load_state_dict(state["reward"])
        self.reward_opt.load_state_dict(state["reward_opt"])
        self.rng.bit_generator.state = state["rng"]
        if "generator" in state:  # (absent from checkpoints made before it was saved)
            self.generator.set_state(state["generator"])
        self.num_updates = int(state.get("num_updates", 0))
        self.load_extra_state(state)
