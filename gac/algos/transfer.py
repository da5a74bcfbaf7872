"""Reward transfer (Section 5.3, Table 3): re-optimise a learned reward in another environment.

Two agents the DMC Workspace trains like any other, built from a *source run* directory:

- `FrozenRewardSAC` (`algo=transfer`): SAC from scratch on the source run's learned reward
  (`reward.pt`: GAC's or GCL's r_theta, AIRL's g), which stays frozen; the env's true reward
  is only evaluated (`eval/episode_reward`), never learned from.
- `SourcePolicy` (`algo=direct`, the DIRECT baseline): the source run's own policy, or with
  `source=expert:<env>` the env's shipped expert (`gac.experts`), acting deterministically in
  the target env, never updated.

Each such run records what it was built from in `source.json` (`gac.experts.describe_source`:
the source's env, algorithm, demonstrations and final return), so its report needs no copy of
the source run.

`check_source` refuses what cannot be transferred: a run without a learned reward (bc, dac,
sac: DAC's logit is a discriminator, not a reward), and observation / action shapes that
differ from the target env's.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from gac.algos.agent import Agent
from gac.algos.imitation import check_state_observations, make_sac, reward_for_critic
from gac.algos.reward_file import load_reward_file
from gac.algos.reward_transforms import AffineReward, RewardEnsemble, RunningMeanReward
from gac.data.batches import TransitionBatch
from gac.data.demos import Demonstrations
from gac.errors import UserError, warn
from gac.experts import (
    expert_source_env,
    load_expert_actor,
    resolve_recorded_file,
    run_demonstrations,
)
from gac.nn.nets import Actor, mean_action
from gac.run.checkpoint import load_checkpoint
from gac.run.run_dir import (
    REWARD_FILE,
    checkpoint_path,
    reward_snapshot_path,
    reward_snapshot_steps,
    run_config_dict,
)

# Algorithms whose saved reward is a reward (Table 3's rows); DAC's is a discriminator logit.
TRANSFERABLE = ("gac", "gcl", "airl")
# Which of a source's rewards SAC maximises (FrozenRewardSAC's `reward_snapshots`).
SNAPSHOT_MODES = ("final", "mean", "running_mean")


def source_config(source: str | Path) -> dict[str, Any]:
    """The resolved config of a source run directory (UserError if it is not one)."""
    return run_config_dict(source, role="transfer source")


def check_shapes(source: Mapping[str, Any], obs_dim: int, action_dim: int, what: str) -> None:
    """Refuse a source whose observation or action dims differ from the target env's."""
    src_obs, src_act = int(source["obs_dim"]), int(source["action_dim"])
    if (src_obs, src_act) != (obs_dim, action_dim):
        raise UserError(
            f"{what} has obs dim {src_obs} and action dim {src_act}; the target env has "
            f"{obs_dim} and {action_dim}"
        )


def load_source_demonstrations(source: str | Path) -> Demonstrations | None:
    """The demonstrations a source run learned its reward from (its recorded `demos` file and
    `num_demos`), or None when the run names none or the file is gone."""
    cfg = source_config(source)
    recorded = cfg.get("demos")
    if not recorded:
        return None
    path = resolve_recorded_file(recorded)
    if not path.is_file():
        warn(
            f"the demonstrations of transfer source {source} ({recorded}) are not on this "
            "machine: eval/reward_corr_demos is not measured"
        )
        return None
    return run_demonstrations(cfg, path, env_name=str(cfg["env"]["name"]))


def load_source_reward(
    source: str | Path, obs_dim: int, action_dim: int, reward_file: str | Path | None = None
) -> nn.Module:
    """The source run's learned reward network (its `reward.pt`, or `reward_file`: another
    reward it saved, e.g. a `rewards/reward_<step>.pt` snapshot), frozen; checks the
    algorithm and the shapes."""
    cfg = source_config(source)
    algo = cfg["algo"]["name"]
    if algo not in TRANSFERABLE:
        raise UserError(
            f"transfer source {source} is a {algo} run, which learns no transferable reward "
            f"(use a {', '.join(TRANSFERABLE)} run, or algo=direct for its policy)"
        )
    path = Path(source) / REWARD_FILE if reward_file is None else Path(reward_file)
    if reward_file is not None and not path.is_file():
        raise UserError(f"reward file {path} of transfer source {source} not found")
    if not path.is_file():
        raise UserError(f"transfer source {source} has no {REWARD_FILE} (train it to the end)")
    return load_frozen_reward(path, obs_dim, action_dim)


def source_reward_snapshots(source: str | Path) -> list[Path]:
    """The reward snapshots a source run saved (`rewards/reward_<step>.pt`), in step order."""
    files = [reward_snapshot_path(source, step) for step in reward_snapshot_steps(source)]
    if not files:
        raise UserError(
            f"reward_snapshots: transfer source {source} saved no rewards/reward_<step>.pt "
            "(train it with rl.reward_snapshot_every_steps=k)"
        )
    return files


def load_frozen_reward(path: str | Path, obs_dim: int, action_dim: int) -> nn.Module:
    """A state reward file (`reward.pt` format), frozen, checked against the target's dims."""
    net = load_reward_file(path)
    if not hasattr(net, "obs_dim"):  # an EncodedReward: learned from pixels
        raise UserError(f"{path} is a reward learned from pixels; transfer is between state "
                        "tasks")  # fmt: skip
    check_shapes(
        {"obs_dim": net.obs_dim, "action_dim": net.action_dim}, obs_dim, action_dim, str(path)
    )
    return net.requires_grad_(False).eval()


def actor_dims(actor_state: Mapping[str, Tensor]) -> dict[str, int]:
    """`{"obs_dim", "action_dim"}` of a SAC actor's state dict (its first and last layers)."""
    weights = [v for k, v in actor_state.items() if k.endswith("weight")]
    return {"obs_dim": int(weights[0].shape[1]), "action_dim": int(weights[-1].shape[0]) // 2}


def source_sac_config(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The SAC arguments a source run's agent was built with (imitation agents nest them
    under `algo.dmc.sac`; SAC and BC runs hold them in `algo.dmc` itself)."""
    dmc = cfg["algo"].get("dmc", {})
    return dict(dmc.get("sac", dmc))


def source_agent_state(source: str | Path) -> dict[str, Any]:
    """The agent state of a source run's final (else latest) checkpoint."""
    path = checkpoint_path(source)
    if path is None:
        raise UserError(f"transfer source {source} has no checkpoint")
    return load_checkpoint(path)["agent"]


# What a warm start (`start="source"`) copies of the source's SAC: its networks and temperature,
# not its optimizer moments or noise generator (each transfer seed draws its own noise).
WARM_START_KEYS = ("encoder", "encoder_target", "actor", "critic", "critic_target")


def load_source_actor(source: str | Path, obs_dim: int, action_dim: int) -> Actor:
    """The source run's SAC actor (any DMC agent built on SAC, or BC), from final/latest.pt;
    `expert:<env>`: the env's shipped expert actor."""
    expert_env = expert_source_env(source)
    if expert_env is not None:
        actor = load_expert_actor(expert_env)
        dims = actor_dims(actor.state_dict())
        check_shapes(dims, obs_dim, action_dim, f"the shipped expert of {expert_env}")
        return actor.requires_grad_(False)
    sac_cfg = source_sac_config(source_config(source))
    agent = source_agent_state(source)
    actor_state = agent["sac"]["actor"] if "sac" in agent else agent.get("actor")
    if actor_state is None:
        raise UserError(f"transfer source {source} holds no SAC actor")
    check_shapes(actor_dims(actor_state), obs_dim, action_dim, f"the policy of {source}")
    actor = Actor(
        obs_dim,
        action_dim,
        int(sac_cfg["hidden_dim"]),
        int(sac_cfg["hidden_depth"]),
        tuple(float(v) for v in sac_cfg["log_std_bounds"]),
    )
    actor.load_state_dict(actor_state)
    return actor.requires_grad_(False).eval()


class FrozenRewardSAC(Agent):
    """SAC trained on a source run's frozen learned reward, from scratch (Table 3) or from the
    source's own SAC.

    Args:
        obs_shape: `(D,)`; action_dim: A; source: the source run directory;
        reward_file: the reward to re-optimise (None: the source's `reward.pt`; else another
            it saved, e.g. `rewards/reward_<step>.pt`);
        sac: SAC's keyword arguments (from the rl preset); `init_temperature: None` takes the
            source run's, so each reward is re-optimised at the temperature it was learned
            with (GAC's sigmoid reward spreads little: experiment=table2_cpu learns it at 0.01);
        start: "scratch" (fresh networks), or "source": the source's SAC networks and
            temperature (`WARM_START_KEYS`; the same architecture), re-optimised from the
            policy that learned the reward (`algo=transfer_finetune`);
        reward_snapshots: "final" (the reward the source ended with, or `reward_file`) or
            "mean": SAC on the mean of every reward snapshot the source saved
            (`rewards/reward_<step>.pt`), the time-average of the game's rewards, as no-regret
            IRL plays it (issue 39: measured to re-teach where the final reward does not);
            "running_mean": at step t the mean of the snapshots the source had saved by its
            own step t (`RunningMeanReward`; the whole mean after the last), the learner led
            along the sequence of averaged rewards the source's game produced;
        reward_ensemble: further reward files; SAC maximises the `reward_ensemble_combine`
            ("mean" or "min") of the source's reward and theirs (a diagnostic);
        reward_scale, reward_shift: SAC maximises scale * r + shift (scale > 0: the reward's
            ordering unchanged, its size against the entropy term changed; a diagnostic);
        demos_in_replay: the replay starts with the source's demonstrations (a diagnostic:
            does a re-optimiser that has seen the expert's transitions find what the reward
            pays for them?);
        device, seed.
    """

    name = "transfer"

    def __init__(
        self,
        obs_shape: tuple[int, ...] | list[int],
        action_dim: int,
        source: str,
        sac: Mapping[str, Any],
        reward_file: str | None = None,
        start: str = "scratch",
        reward_snapshots: str = "final",
        reward_ensemble: list[str] | None = None,
        reward_ensemble_combine: str = "mean",
        reward_scale: float = 1.0,
        reward_shift: float = 0.0,
        demos_in_replay: bool = False,
        device: str | torch.device = "cpu",
        seed: int = 0,
    ) -> None:
        if start not in ("scratch", "source"):
            raise UserError(f"start must be scratch or source; got {start!r}")
        obs_dim = check_state_observations(obs_shape, self.name)
        self.source = str(source)
        self.device = torch.device(device)
        if reward_snapshots not in SNAPSHOT_MODES:
            raise UserError(
                f"reward_snapshots must be one of {', '.join(SNAPSHOT_MODES)}; got "
                f"{reward_snapshots!r}"
            )
        if reward_snapshots != "final" and (reward_file is not None or reward_ensemble):
            raise UserError(f"reward_snapshots={reward_snapshots} takes every snapshot: it is "
                            "not combined with reward_file or reward_ensemble")  # fmt: skip
        self.reward_clock: RunningMeanReward | None = None
        if reward_snapshots != "final":
            snapshots = source_reward_snapshots(source)
            members = [load_source_reward(source, obs_dim, int(action_dim), p) for p in snapshots]
            if reward_snapshots == "mean":
                reward = RewardEnsemble(members, "mean")
            else:
                reward = self.reward_clock = RunningMeanReward(
                    members, reward_snapshot_steps(source)
                )
        else:
            reward = load_source_reward(source, obs_dim, int(action_dim), reward_file)
        if reward_ensemble:
            others = [load_frozen_reward(p, obs_dim, int(action_dim)) for p in reward_ensemble]
            reward = RewardEnsemble([reward, *others], reward_ensemble_combine)
        if (float(reward_scale), float(reward_shift)) != (1.0, 0.0):
            reward = AffineReward(reward, reward_scale, reward_shift)
        self.reward_net = reward.requires_grad_(False).eval().to(self.device)
        sac = dict(sac)
        if sac.get("init_temperature") is None:
            sac["init_temperature"] = source_sac_config(source_config(source))["init_temperature"]
        self.sac = make_sac(obs_shape, action_dim, sac, self.device, seed)
        self.sac.reward_fn = self.policy_reward
        self.source_demos = load_source_demonstrations(source)
        if demos_in_replay and self.source_demos is None:
            raise UserError(
                f"demos_in_replay: transfer source {source} names no demonstrations file that "
                "exists"
            )
        self.demos_in_replay = bool(demos_in_replay)
        if start == "source":
            self.start_from_source()

    def start_from_source(self) -> None:
        """Copy the source's SAC networks and temperature into this SAC (UserError if the
        architectures differ, e.g. another rl preset)."""
        state = source_agent_state(self.source).get("sac")
        if state is None:
            raise UserError(f"transfer source {self.source} holds no SAC to start from")
        try:
            for key in WARM_START_KEYS:
                getattr(self.sac, key).load_state_dict(state[key])
        except RuntimeError as exc:  # shape mismatch
            raise UserError(
                f"the SAC of {self.source} does not fit this run's (use the source's rl preset): "
                f"{str(exc).splitlines()[0]}"
            ) from None
        with torch.no_grad():
            self.sac.log_alpha.copy_(state["log_alpha"])

    def policy_reward(self, obs: Tensor, action: Tensor, next_obs: Tensor) -> Tensor:
        """r_theta(x, a) `[B, 1]` of the frozen source reward."""
        return reward_for_critic(self.reward_net, obs, action)

    def act(self, obs: np.ndarray, eval_mode: bool) -> np.ndarray:
        return self.sac.act(obs, eval_mode)

    def update(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        if self.reward_clock is not None:  # reward_snapshots=running_mean
            self.reward_clock.set_step(step)
        metrics = self.sac.update(batch, step)
        if self.reward_clock is not None:
            metrics["train/reward_snapshots_averaged"] = float(self.reward_clock.active)
        return metrics

    def replay_prefill(self) -> Demonstrations | None:
        """The source's demonstrations with `demos_in_replay`, else None."""
        return self.source_demos if self.demos_in_replay else None

    def learned_reward(self) -> nn.Module:
        return self.reward_net

    def reference_demonstrations(self) -> Demonstrations | None:
        """The source's demonstrations (their true rewards are the source env's)."""
        return self.source_demos

    def state_dict(self) -> dict[str, Any]:
        # the reward is frozen: saved so a checkpoint is self-contained and checkable
        return {"sac": self.sac.state_dict(), "reward": self.reward_net.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.sac.load_state_dict(state["sac"])
        self.reward_net.load_state_dict(state["reward"])


class SourcePolicy(Agent):
    """DIRECT: the source run's policy (or `expert:<env>`'s), deterministic, never trained."""

    name = "direct"
    learns = False

    def __init__(
        self,
        obs_shape: tuple[int, ...] | list[int],
        action_dim: int,
        source: str,
        device: str | torch.device = "cpu",
        seed: int = 0,
    ) -> None:
        obs_dim = check_state_observations(obs_shape, self.name)
        self.source = str(source)
        self.device = torch.device(device)
        self.actor = load_source_actor(source, obs_dim, int(action_dim)).to(self.device)

    def act(self, obs: np.ndarray, eval_mode: bool) -> np.ndarray:
        return mean_action(self.actor, obs, self.device)

    def update(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        return {}

    def state_dict(self) -> dict[str, Any]:
        return {"actor": self.actor.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.actor.load_state_dict(state["actor"])
