"""Pixel demonstrations from a state expert: the expert acts on states, the file holds pixels.

A DMC task's state expert (a trained run or a shipped actor) is rolled out in the env built
under the task's *pixel* protocol (`conf/env/<env>_pixels.yaml`: image_size, frame_stack,
action_repeat). At every agent step the expert sees the flattened state observation of the
same physics (dm_control's `task.get_observation(physics)`, flattened exactly as
`wrappers.FlattenObservation` does, in observation-spec order), and the file records the pixel
observation x_t `[3 * frame_stack, H, W]` uint8 of that step. Rewards, discounts and returns
are the pixel env's own, so they are the true ones under the pixel protocol: a state expert
trained at action repeat 1 acts every `action_repeat` physics steps here, and its return can
differ a little from its state return.

The result is an ordinary demonstrations file (`gac.data.demos`, schema version 1) of env
`<env>_pixels`, which pixel imitation runs read with `demos=<file>`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import dm_env
import numpy as np
import torch

from gac.data.demos import Demonstrations
from gac.envs import wrappers
from gac.envs.configs import load_env_config
from gac.envs.dmc import make_env, unwrapped
from gac.envs.rollout import run_episode
from gac.errors import UserError

# A deterministic state policy: flattened state obs[D] float32 -> action[A] in [-1, 1].
StatePolicy = Callable[[np.ndarray], np.ndarray]


class PixelProtocol(NamedTuple):
    """The pixel config of a DMC task (`conf/env/<state env>_pixels.yaml`)."""

    env_name: str  # the pixel env's config name, e.g. cartpole_swingup_pixels
    domain: str
    task: str
    image_size: int  # H = W
    frame_stack: int  # K: obs is [3 * K, H, W]
    action_repeat: int  # physics steps per agent step

    @property
    def obs_shape(self) -> tuple[int, int, int]:
        return (3 * self.frame_stack, self.image_size, self.image_size)

    def make_env(self, seed: int) -> dm_env.Environment:
        """The pixel env of this protocol, seeded with `seed`."""
        return make_env(
            self.domain,
            self.task,
            seed=seed,
            from_pixels=True,
            action_repeat=self.action_repeat,
            frame_stack=self.frame_stack,
            image_size=self.image_size,
        )


def pixel_protocol(state_env: str, conf_dir: str | Path) -> PixelProtocol:
    """Read `<conf_dir>/env/<state_env>_pixels.yaml`; UserError if there is none (or it is not a
    pixel config)."""
    path = Path(conf_dir) / "env" / f"{state_env}_pixels.yaml"
    if not path.is_file():
        have = sorted(p.stem for p in path.parent.glob("*_pixels.yaml"))
        raise UserError(
            f"no pixel config for {state_env!r} ({path} does not exist); pixel configs: "
            f"{', '.join(have)}"
        )
    cfg = load_env_config(conf_dir, f"{state_env}_pixels")  # with its base's keys
    if cfg.get("family") != "dmc" or not cfg.get("from_pixels", False):
        raise UserError(f"{path} is not a DMC pixel config (family: dmc, from_pixels: true)")
    return PixelProtocol(
        env_name=str(cfg.name),
        domain=str(cfg.domain),
        task=str(cfg.task),
        image_size=int(cfg.get("image_size", 84)),
        frame_stack=int(cfg.get("frame_stack", 3)),
        action_repeat=int(cfg.get("action_repeat", 1)),
    )


def state_reader(env: dm_env.Environment) -> Callable[[], np.ndarray]:
    """A function giving the flattened state observation `[D]` float32 of `env`'s physics now:
    the observation the state env (`make_env(..., from_pixels=False)`) would return."""
    inner = unwrapped(env)
    keys = wrappers.FlattenObservation(inner).keys  # the state env's order (spec order)

    def read() -> np.ndarray:
        return wrappers.flatten_observation(inner.task.get_observation(inner.physics), keys)

    return read


class PixelEpisode(NamedTuple):
    """One episode of T transitions recorded under the pixel protocol."""

    obs: np.ndarray  # [T + 1, 3K, H, W] uint8: x_0 .. x_T
    action: np.ndarray  # [T + 1, A] float32: the expert's a_t at x_0 .. x_T (a_T not taken)
    reward: np.ndarray  # [T] float64: r_t, summed over the action repeat
    discount: np.ndarray  # [T] float32: 1, or 0 at a true terminal


def rollout_pixel_episode(
    policy: StatePolicy, env: dm_env.Environment, max_steps: int | None = None
) -> PixelEpisode:
    """One episode of `policy` acting on states in the pixel env `env` (from its reset to its
    time limit, or `max_steps` agent steps when given; a cut is not a terminal: discount 1)."""
    read_state = state_reader(env)
    episode = run_episode(env, lambda _: policy(read_state()), max_steps)
    action = [*episode.action, policy(read_state())]  # a_T at x_T, not taken
    obs, reward, discount = episode.obs, episode.reward, episode.discount
    return PixelEpisode(
        obs=np.stack(obs),
        action=np.stack(action).astype(np.float32),
        reward=np.asarray(reward, dtype=np.float64),
        discount=np.asarray(discount, dtype=np.float32),
    )


def make_pixel_demonstrations(
    policy: StatePolicy,
    protocol: PixelProtocol,
    num_episodes: int,
    seed: int,
    metadata: dict[str, Any] | None = None,
    max_steps: int | None = None,
) -> Demonstrations:
    """`num_episodes` episodes of the state `policy` in `protocol`'s pixel env seeded `seed`, as
    `Demonstrations` of env `protocol.env_name` (next_action = the expert's action at x_{t+1},
    also at an episode's end). `metadata` is added to from_pixels, action_repeat, frame_stack,
    image_size, seed (and max_steps when given)."""
    if num_episodes < 1:
        raise ValueError(f"num_episodes must be >= 1, got {num_episodes}")
    if max_steps is not None and max_steps < 1:
        raise ValueError(f"max_steps must be >= 1, got {max_steps}")
    env = protocol.make_env(seed)
    episodes = [rollout_pixel_episode(policy, env, max_steps) for _ in range(num_episodes)]

    def cat(key: str, part: slice = slice(None)) -> torch.Tensor:
        return torch.as_tensor(np.concatenate([getattr(ep, key)[part] for ep in episodes]))

    returns = [float(np.sum(ep.reward)) for ep in episodes]
    info: dict[str, Any] = {
        "from_pixels": True,
        "action_repeat": protocol.action_repeat,
        "frame_stack": protocol.frame_stack,
        "image_size": protocol.image_size,
        "seed": int(seed),
    }
    if max_steps is not None:
        info["max_steps"] = int(max_steps)
    return Demonstrations(
        env_name=protocol.env_name,
        obs=cat("obs", slice(None, -1)),
        action=cat("action", slice(None, -1)),
        reward=cat("reward").float(),
        next_obs=cat("obs", slice(1, None)),
        next_action=cat("action", slice(1, None)),
        discount=cat("discount"),
        episode_lengths=torch.tensor([len(ep.reward) for ep in episodes], dtype=torch.int64),
        episode_returns=torch.tensor(returns, dtype=torch.float64),
        metadata={**info, **(metadata or {})},
    )
