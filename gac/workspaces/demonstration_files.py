"""What `gac-demos` records: a trained DMC policy's episodes as a demonstrations file
(`demonstrations_of`), and the state expert whose episodes `gac-demos pixels=true` records as
pixels (`pixel_demo_source`: a DMC state run or a shipped expert)."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import torch

from gac.data.demos import Demonstrations
from gac.data.pixel_demos import PixelProtocol, pixel_protocol
from gac.envs.rollout import Episode
from gac.errors import UserError
from gac.experts import ACTOR_FILE, EXPERTS_DIR, expert_info, load_expert_policy
from gac.run.run_dir import read_run_config
from gac.workspace import make_workspace

# Demonstration episodes are seeded apart from training and evaluation (the run's seed + this).
DEMO_SEED_OFFSET = 200_000


def demonstrations_of(
    episodes: list[Episode],
    act: Callable[[np.ndarray], np.ndarray],
    env_name: str,
    metadata: dict[str, Any],
) -> Demonstrations:
    """`episodes` (x_0..x_T, actions, rewards, discounts each) as `Demonstrations`; the last
    transition's `next_action` is `act(x_T)`, the policy's deterministic action there."""
    obs = np.concatenate([np.stack(ep.obs[:-1]) for ep in episodes])
    next_obs = np.concatenate([np.stack(ep.obs[1:]) for ep in episodes])
    action = np.concatenate([np.stack(ep.action) for ep in episodes])
    next_action = np.concatenate([np.stack([*ep.action[1:], act(ep.obs[-1])]) for ep in episodes])
    return Demonstrations(
        env_name=env_name,
        obs=torch.as_tensor(obs),
        action=torch.as_tensor(action, dtype=torch.float32),
        reward=torch.as_tensor(np.concatenate([ep.reward for ep in episodes])).float(),
        next_obs=torch.as_tensor(next_obs),
        next_action=torch.as_tensor(next_action, dtype=torch.float32),
        discount=torch.as_tensor(np.concatenate([ep.discount for ep in episodes])).float(),
        episode_lengths=torch.tensor([len(ep.action) for ep in episodes]),
        episode_returns=torch.tensor([ep.total_reward for ep in episodes], dtype=torch.float64),
        metadata=metadata,
    )


class PixelDemoSource(NamedTuple):
    """A state expert whose episodes `gac-demos pixels=true` records as pixels."""

    policy: Callable[[np.ndarray], np.ndarray]  # flattened state [D] -> action [A], deterministic
    protocol: PixelProtocol  # the pixel env's (conf/env/<env>_pixels.yaml)
    seed: int  # of the demonstrations: the expert's seed + DEMO_SEED_OFFSET
    metadata: dict[str, Any]  # recorded in the demonstrations file


def pixel_demo_source(run: str | None, expert: str | None, conf_dir: str | Path) -> PixelDemoSource:
    """The state expert of `gac-demos pixels=true`: a DMC state run's own policy (`run`: its
    directory; final, else latest checkpoint) or a shipped expert (`expert`: its env name), with
    the pixel protocol of its env in `conf_dir`."""
    if run:
        cfg = read_run_config(run)
        env = cfg.env
        if env.get("family") != "dmc" or env.get("from_pixels", False):
            kind = "pixel" if env.get("from_pixels", False) else f"{env.get('family')}"
            raise UserError(
                f"pixels=true takes a DMC state run; {run} is a {kind} run (env={env.name})"
            )
        protocol = pixel_protocol(str(env.name), conf_dir)
        if (protocol.domain, protocol.task) != (env.domain, env.task):
            raise UserError(
                f"{protocol.env_name} is {protocol.domain}_{protocol.task}, but the run's "
                f"env {env.name} is {env.domain}_{env.task}"
            )
        ws = make_workspace(cfg, run)
        step = ws.load_policy()
        metadata = {
            "source": str(ws.run_dir),
            "checkpoint_step": step,
            "algo": str(cfg.algo.name),
            "state_env": str(env.name),
        }
        policy = partial(ws.agent.act, eval_mode=True)
        return PixelDemoSource(policy, protocol, int(cfg.seed) + DEMO_SEED_OFFSET, metadata)
    state_env = str(expert)
    info = expert_info(state_env)  # a clear error if none is shipped
    protocol = pixel_protocol(state_env, conf_dir)
    metadata = {"source": str(EXPERTS_DIR / state_env / ACTOR_FILE), "state_env": state_env}
    seed = int(info["seed"]) + DEMO_SEED_OFFSET
    return PixelDemoSource(load_expert_policy(state_env).act, protocol, seed, metadata)
