"""The episode a preemption interrupted, as a checkpoint entry (`latest.pt`'s
`episode_in_progress`), and its way back into the DMC loop.

A DMC loop stopped mid-episode (gac.run.preemption) snapshots the env chain's `get_state()` (see
gac.envs.wrappers), the current time step and the loop's variables as plain containers of numbers
and numeric arrays; the resumed loop restores them and continues that episode, so the run's
records and final checkpoint are those of an uninterrupted run, bit for bit.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import dm_env
import numpy as np


class EpisodeProgress(NamedTuple):
    """The DMC loop's variables inside an episode."""

    time_step: dm_env.TimeStep  # the current one: its observation `obs[D]` or `[K*C, H, W]`
    episode_reward: float  # the return so far
    episode_length: int  # agent steps so far
    next_checkpoint: int  # the step of the next regular checkpoint
    update_metrics: dict[str, float]  # the latest update's (logged at the next log step)


def snapshot_episode(env: Any, progress: EpisodeProgress) -> dict[str, Any]:
    """`progress` and `env.get_state()` as a checkpoint entry: `env`, `time_step` (step type,
    reward, discount, observation as the agent sees it), `episode_reward`, `episode_length`,
    `next_checkpoint` and `update_metrics`."""
    time_step = progress.time_step
    return {
        "env": env.get_state(),
        "time_step": {
            "step_type": int(time_step.step_type),
            "reward": float(time_step.reward),
            "discount": float(time_step.discount),
            "observation": np.array(time_step.observation),
        },
        "episode_reward": float(progress.episode_reward),
        "episode_length": int(progress.episode_length),
        "next_checkpoint": int(progress.next_checkpoint),
        "update_metrics": dict(progress.update_metrics),
    }


def restore_episode(env: Any, episode: dict[str, Any]) -> EpisodeProgress:
    """Put `snapshot_episode`'s env state back into `env`; returns the loop's variables."""
    env.set_state(episode["env"])
    saved = episode["time_step"]
    time_step = dm_env.TimeStep(
        step_type=dm_env.StepType(int(saved["step_type"])),
        reward=float(saved["reward"]),
        discount=float(saved["discount"]),
        observation=np.array(saved["observation"]),
    )
    return EpisodeProgress(
        time_step,
        float(episode["episode_reward"]),
        int(episode["episode_length"]),
        int(episode["next_checkpoint"]),
        dict(episode["update_metrics"]),
    )
