"""Learned-reward imitation over SAC: the base of DAC, AIRL, GCL and GAC.

`LearnedRewardImitation` holds the SAC learner (its replay is the Workspace's), the expert
demonstrations and their sampler, a learned reward network with one Adam optimizer, and swaps
SAC's `reward_fn` for the learned reward. Its `update` is the shared skeleton:

    update_models(batch, step)              every step (GAC: the two Q-gradient networks)
    update_reward(batch, step)              every `reward_update_every_steps` steps
    sac.update(batch, step)                 one SAC step on the learned reward

Subclasses implement `update_reward` and `policy_reward` (the reward SAC maximises, `[B, 1]`),
and may override `update_models`. The learned reward network (`self.reward_net`) is saved in
`state_dict()` and, with its constructor arguments, by `save_reward(path)` as `reward.pt`.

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
from gac.algos.reward_normalization import NORMALIZATIONS, RewardStandardizer
from gac.algos.sac import SAC, squashed_gaussian_sample
from gac.augment import random_shift
from gac.checkpoint import load_checkpoint, save_checkpoint
from gac.data.batches import TransitionBatch
from gac.data.demos import Demonstrations
from gac.errors import SettingError, UserError
from gac.losses import squashed_gaussian_log_prob
from gac.nets import PixelEncoder
from gac.run_dir import REWARD_FILE, checkpoint_dir, checkpoint_path
from gac.score.networks import RewardMLP

REWARD_FORMAT = "gac.learned_reward"
REWARD_OPTIMIZERS = {"adam": torch.optim.Adam, "sgd": torch.optim.SGD}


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


def check_state_observations(obs_shape: tuple[int, ...] | list[int], algo: str) -> int:
    """The observation dim D of `(D,)` states; raises ValueError for pixels (not supported)."""
    shape = tuple(int(n) for n in obs_shape)
    if len(shape) != 1:
        raise SettingError(
            f"{algo} works on state observations (D,); got obs_shape {shape} (reward transfer "
            "is defined between state tasks)"
        )
    return shape[0]


# The reward networks a `reward.pt` may name, by kind (never by an importable class path), and
# the class paths that files written before kinds existed name, mapped to their kind.
REWARD_KINDS: dict[str, type[nn.Module]] = {
    "reward_mlp": RewardMLP,
    "encoded_reward": EncodedReward,
}
LEGACY_REWARD_CLASSES = {
    "gac.score.networks.RewardMLP": "reward_mlp",
    "gac.algos.imitation.EncodedReward": "encoded_reward",
}


def _reward_kind(net: nn.Module) -> str:
    for kind, cls in REWARD_KINDS.items():
        if type(net) is cls:
            return kind
    raise TypeError(f"{type(net).__qualname__} is not a registered reward kind ({REWARD_KINDS})")


def save_reward_file(path: str | Path, reward_net: nn.Module, kwargs: dict[str, Any]) -> Path:
    """Write `reward.pt`: {format, kind, kwargs, state_dict} (atomic), for `gac-transfer`."""
    state = {
        "format": REWARD_FORMAT,
        "kind": _reward_kind(reward_net),
        "kwargs": dict(kwargs),
        "state_dict": {k: v.detach().cpu() for k, v in reward_net.state_dict().items()},
    }
    path = Path(path)
    save_checkpoint(path, state)
    return path


def _reward_mlp_kwargs(kwargs: Any, where: str) -> dict[str, Any]:
    """RewardMLP's arguments from a file, checked: positive int sizes, a bool `sigmoid`."""
    if not isinstance(kwargs, dict):
        raise UserError(f"{where}: kwargs must be a dict; got {type(kwargs).__name__}")
    sizes = {"obs_dim": 1, "action_dim": 1, "hidden_dim": 1, "hidden_depth": 0}
    unknown = sorted(set(kwargs) - set(sizes) - {"sigmoid", "state_only"})
    missing = sorted({"obs_dim", "action_dim"} - set(kwargs))
    if unknown or missing:
        raise UserError(
            f"{where}: the reward's kwargs do not fit {RewardMLP.__name__} (unknown "
            f"{unknown or 'none'}, missing {missing or 'none'})"
        )
    out: dict[str, Any] = {}
    for key, least in sizes.items():
        if key in kwargs:
            value = kwargs[key]
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise UserError(
                    f"{where}: kwargs.{key} must be an integer >= {least}; got {value!r}"
                )
            out[key] = value
    for flag in ("sigmoid", "state_only"):
        if flag in kwargs:
            if not isinstance(kwargs[flag], bool):
                raise UserError(f"{where}: kwargs.{flag} must be true or false")
            out[flag] = kwargs[flag]
    return out


def _build_reward(kind: str, kwargs: Any, where: str) -> nn.Module:
    if kind == "reward_mlp":
        return RewardMLP(**_reward_mlp_kwargs(kwargs, where))
    if not isinstance(kwargs, dict) or set(kwargs) != {"obs_shape", "reward"}:
        raise UserError(f"{where}: an encoded_reward's kwargs are {{obs_shape, reward}}")
    shape = kwargs["obs_shape"]
    if not (
        isinstance(shape, list | tuple)
        and len(shape) == 3
        and all(isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in shape)
    ):
        raise UserError(f"{where}: kwargs.obs_shape must be 3 positive integers; got {shape!r}")
    return EncodedReward(list(shape), _reward_mlp_kwargs(kwargs["reward"], where))


def load_reward_file(path: str | Path) -> nn.Module:
    """Rebuild the reward network saved by `save_reward_file`, from its registered kind (a
    file of an older format names its class: only `LEGACY_REWARD_CLASSES` are accepted) with
    checked sizes; every weight must fit the network's shape and be finite (else UserError)."""
    state = load_checkpoint(path)  # tensors and plain containers only; finite
    if state.get("format") != REWARD_FORMAT:
        raise UserError(f"{path} is not a gac learned-reward file (no format={REWARD_FORMAT!r})")
    kind = state.get("kind", LEGACY_REWARD_CLASSES.get(str(state.get("class"))))
    if kind not in REWARD_KINDS:
        named = state.get("kind", state.get("class"))
        raise UserError(
            f"{path} names the reward {named!r}; the kinds are {', '.join(REWARD_KINDS)}"
        )
    net = _build_reward(kind, state.get("kwargs"), str(path))
    weights = state.get("state_dict")
    if not isinstance(weights, dict) or not all(
        isinstance(v, torch.Tensor) for v in weights.values()
    ):
        raise UserError(f"{path}: state_dict must map names to tensors")
    expected = net.state_dict()
    if set(weights) != set(expected):
        raise UserError(
            f"{path}: the weights do not fit a {kind} of these kwargs (missing "
            f"{sorted(set(expected) - set(weights)) or 'none'}, unexpected "
            f"{sorted(set(weights) - set(expected)) or 'none'})"
        )
    for key, value in weights.items():
        if value.shape != expected[key].shape:
            raise UserError(
                f"{path}: {key} has shape {tuple(value.shape)}; the kwargs give "
                f"{tuple(expected[key].shape)}"
            )
    net.load_state_dict(weights)
    return net


def export_reward(run_dir: str | Path) -> Path:
    """Write `<run dir>/reward.pt` from the run's final (else latest) checkpoint."""
    ckpt = checkpoint_path(run_dir)
    if ckpt is None:
        raise UserError(f"no checkpoint in {checkpoint_dir(run_dir)}")
    agent = load_checkpoint(ckpt)["agent"]
    if "reward" not in agent or "reward_kwargs" not in agent:
        raise UserError(f"{ckpt} holds no learned reward (not an imitation run)")
    kwargs = _reward_mlp_kwargs(agent["reward_kwargs"], str(ckpt))
    net = RewardMLP(**kwargs)
    net.load_state_dict(agent["reward"])
    return save_reward_file(Path(run_dir) / REWARD_FILE, net, kwargs)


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
        reward_update_until_step: env step after which the reward is frozen (None: never; the
            authors' GAC stops at 2e6 of 8e6 steps).
        reward_lr_decay: "constant" or "linear" (the reward's lr falls linearly from
            `reward_lr` at step 0 to 0 at `reward_update_until_step`).
        warmup_updates: the first `warmup_updates` calls of `update` run only `update_models`
            (GAC: the Q-gradient networks), no reward or SAC step (the authors' 100).
        reward_normalization: "none" (SAC maximises `policy_reward`) or "standardize" (SAC
            maximises it standardised by EMA batch statistics, gac.algos.reward_normalization,
            with `reward_normalization_momentum`).
        expert_batch_size: demonstration transitions per reward step (None: the replay batch's).
        reward_optimizer: "adam" (each parameter steps ~`reward_lr` whatever the direction's
            size) or "sgd" (theta + reward_lr * direction, Algorithm 3's own step, which
            shrinks with the direction as the learner matches the expert).
        sac_reset_every_steps: a variant, not the paper's: every this many env steps while the
            reward still learns (before `reward_update_until_step`), SAC's actor, critic,
            temperature and optimizers restart from fresh weights (a new seed) while the reward
            and the other learned networks persist, so the reward keeps meeting a learner that
            explores afresh (None: never). States only.
        sac_reset_clears_replay: with `sac_reset_every_steps`, also empty the replay at each
            restart and take the seed steps again (`restart_point`), so each restarted SAC
            learns from scratch exactly as a re-optimisation of the reward would, and the
            reward meets the states such a learner explores (False: the replay is kept, and the
            fresh SAC learns from the old policy's transitions too).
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
        reward_update_until_step: int | None = None,
        reward_lr_decay: str = "constant",
        warmup_updates: int = 0,
        reward_normalization: str = "none",
        reward_normalization_momentum: float = 0.99,
        expert_batch_size: int | None = None,
        reward_optimizer: str = "adam",
        sac_reset_every_steps: int | None = None,
        sac_reset_clears_replay: bool = False,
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
        if reward_lr_decay not in ("constant", "linear"):
            raise SettingError(
                f"reward_lr_decay must be constant or linear; got {reward_lr_decay!r}"
            )
        if reward_lr_decay == "linear" and reward_update_until_step is None:
            raise SettingError("reward_lr_decay=linear needs reward_update_until_step")
        if reward_update_until_step is not None and reward_update_until_step < 1:
            raise SettingError(
                f"reward_update_until_step must be >= 1; got {reward_update_until_step}"
            )
        if warmup_updates < 0:
            raise SettingError(f"warmup_updates must be >= 0; got {warmup_updates}")
        if reward_optimizer not in REWARD_OPTIMIZERS:
            raise SettingError(
                f"reward_optimizer must be one of {', '.join(REWARD_OPTIMIZERS)}; got "
                f"{reward_optimizer!r}"
            )
        if sac_reset_every_steps is not None and int(sac_reset_every_steps) < 1:
            raise SettingError(f"sac_reset_every_steps must be >= 1; got {sac_reset_every_steps}")
        if sac_reset_every_steps is not None and len(obs_shape) != 1:
            raise SettingError(
                "sac_reset_every_steps works on state observations: from pixels the reward reads "
                "SAC's encoder, which a reset would replace"
            )
        if sac_reset_clears_replay and sac_reset_every_steps is None:
            raise SettingError("sac_reset_clears_replay needs sac_reset_every_steps (a restart)")
        if reward_normalization not in NORMALIZATIONS:
            raise SettingError(
                f"reward_normalization must be one of {', '.join(NORMALIZATIONS)}; got "
                f"{reward_normalization!r}"
            )
        self.reward_lr = float(reward_lr)
        self.reward_update_until_step = (
            None if reward_update_until_step is None else int(reward_update_until_step)
        )
        self.reward_lr_decay = reward_lr_decay
        self.warmup_updates = int(warmup_updates)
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
        self.sac_args = (tuple(obs_shape), int(action_dim), dict(sac), int(seed))
        self.sac_reset_every_steps = (
            None if sac_reset_every_steps is None else int(sac_reset_every_steps)
        )
        self.sac_reset_clears_replay = bool(sac_reset_clears_replay)
        self.sac = make_sac(obs_shape, action_dim, sac, self.device, seed)
        # what the learned networks read: the state, or the pixel encoder's features
        self.feature_dim = self.sac.encoder.feature_dim if self.from_pixels else self.obs_shape[0]
        self.reward_normalizer = (
            RewardStandardizer(reward_normalization_momentum)
            if reward_normalization == "standardize"
            else None
        )
        self.sac.reward_fn = (
            self.policy_reward if self.reward_normalizer is None else self.sac_reward
        )
        self.rng = np.random.default_rng(seed + 1)  # demo sampling, apart from the Workspace's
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
        self.reward_opt = REWARD_OPTIMIZERS[reward_optimizer](
            self.reward_parameters(), lr=reward_lr
        )
        self.last_reward_metrics: dict[str, float] = {}

    # ----- hooks for subclasses ---------------------------------------------------------------
    def build(self, seed: int) -> None:
        """Create extra networks (inside the seeded RNG scope of `__init__`)."""

    def reward_parameters(self) -> list[nn.Parameter]:
        """Parameters the reward optimizer steps (AIRL adds its shaping network h)."""
        return list(self.reward_net.parameters())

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

    def sac_reward(self, obs: Tensor, action: Tensor, next_obs: Tensor) -> Tensor:
        """`policy_reward` standardised (reward_normalization=standardize) `[B, 1]`."""
        assert self.reward_normalizer is not None
        return self.reward_normalizer(self.policy_reward(obs, action, next_obs))

    def learned_reward(self) -> nn.Module:
        """r_theta as a module of (obs, action): the reward net, or (pixels) encoder + head."""
        if self.from_pixels:
            return EncodedReward.of(self.sac.encoder_target, self.reward_net)
        return self.reward_net

    def reference_demonstrations(self) -> Demonstrations:
        return self.demos

    def reward_lr_at(self, step: int) -> float:
        """The reward's step size at env step `step` (0 once the reward is frozen)."""
        until = self.reward_update_until_step
        if until is not None and step >= until:
            return 0.0
        if self.reward_lr_decay == "linear":
            return self.reward_lr * (1.0 - step / until)
        return self.reward_lr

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

    def resets_sac_at(self, step: int) -> bool:
        """Whether SAC restarts at env step `step` (`sac_reset_every_steps`, while the reward
        learns)."""
        every, until = self.sac_reset_every_steps, self.reward_update_until_step
        if every is None or step <= 0 or step % every != 0:
            return False
        return until is None or step < until

    def restart_point(self, step: int) -> bool:
        """With `sac_reset_clears_replay`: restart SAC at a reset step before it acts, and ask
        the Workspace for an empty replay and fresh seed steps (True)."""
        if not (self.sac_reset_clears_replay and self.resets_sac_at(step)):
            return False
        self.reset_sac(step)
        return True

    def reset_sac(self, step: int) -> None:
        """A fresh SAC (new weights, temperature, optimizers and noise, seeded by `step`) on the
        same reward; the reward and the other learned networks are kept, and the replay too
        unless `sac_reset_clears_replay` (then the Workspace empties it, `restart_point`)."""
        obs_shape, action_dim, sac, seed = self.sac_args
        reward_fn = self.sac.reward_fn
        self.sac = make_sac(obs_shape, action_dim, sac, self.device, seed + 1_000_003 * step)
        self.sac.reward_fn = reward_fn

    def update(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        """update_models, then update_reward every N_theta steps (while its lr is > 0), then one
        SAC step; during the first `warmup_updates` calls only update_models. At a
        `sac_reset_every_steps` step SAC first restarts from fresh weights."""
        if self.resets_sac_at(step) and not self.sac_reset_clears_replay:
            self.reset_sac(step)  # (with an empty replay `restart_point` restarted it)
        self.num_updates += 1
        metrics = self.update_models(batch, step)
        if self.num_updates <= self.warmup_updates:
            return metrics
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
            "num_updates": self.num_updates,
            "reward_normalizer": (
                None if self.reward_normalizer is None else self.reward_normalizer.state_dict()
            ),
            **self.extra_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.sac.load_state_dict(state["sac"])
        self.reward_net.load_state_dict(state["reward"])
        self.reward_opt.load_state_dict(state["reward_opt"])
        self.rng.bit_generator.state = state["rng"]
        self.num_updates = int(state.get("num_updates", 0))
        if self.reward_normalizer is not None and state.get("reward_normalizer") is not None:
            self.reward_normalizer.load_state_dict(state["reward_normalizer"])
        self.load_extra_state(state)
