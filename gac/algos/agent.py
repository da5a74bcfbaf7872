"""The agent protocol the DMC Workspace drives: one base class with the optional hooks.

Every DMC agent (SAC, BC, the learned-reward imitation agents) derives from `Agent`. The
Workspace calls only these methods; optional capabilities have a default here instead of being
probed with `hasattr`:

    act(obs, eval_mode) -> action          required
    update(batch, step) -> metrics         required (one call per env step after the seed steps;
                                           never for an agent with `learns = False`)
    state_dict() / load_state_dict(state)  required
    observe_reset(obs)                     every episode start, seed steps included (default: no-op)
    restart_point(step) -> bool            every env step of a learning agent, before it acts: True
                                           when it restarted its learner from scratch there, so the
                                           Workspace empties the replay and takes seed steps again
                                           (default: False)
    learned_reward() -> nn.Module | None   the learned r_theta(x, a), if any (default: None)
    reference_demonstrations() -> Demonstrations | None
                                           the demonstrations that reward was learned from
                                           (default: None)
    save_reward(path) -> Path | None       write it as reward.pt (default: nothing to save)
    check_q_gradients(rollouts) -> dict    learned Eq. 7 vs Monte Carlo (default: not available)
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any

import numpy as np
from torch import Tensor, nn

from gac.data.batches import TransitionBatch
from gac.data.demos import Demonstrations


class CapabilityError(RuntimeError):
    """An agent was asked for a capability its algorithm does not have."""


class Agent(ABC):
    """Base of every agent the DMC Workspace trains (see module doc)."""

    name = "agent"
    learns = True  # False: the Workspace never calls `update` (and takes no random seed steps)

    @abstractmethod
    def act(self, obs: np.ndarray, eval_mode: bool) -> np.ndarray:
        """An action for one observation (deterministic when `eval_mode`)."""

    @abstractmethod
    def update(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        """One training step on a replay batch; returns `train/*` metrics."""

    @abstractmethod
    def state_dict(self) -> dict[str, Any]:
        """Everything a resumed run needs."""

    @abstractmethod
    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Inverse of `state_dict`."""

    def observe_reset(self, obs: np.ndarray) -> None:
        """Called with the first observation of every training episode (a draw of P_0)."""
        return None

    def restart_point(self, step: int) -> bool:
        """Called at every env step `step` of a learning agent, before it acts: an agent that
        restarts its learner from scratch here does so and returns True, and the Workspace
        then empties the replay and takes `rl.seed_steps` random steps again, as a fresh run
        would. Default: never."""
        return False

    def replay_prefill(self) -> Demonstrations | None:
        """Transitions the Workspace puts in a fresh run's replay before the first step (e.g.
        demonstrations a re-optimiser learns from beside its own data), or None (default)."""
        return None

    def learned_reward(self) -> nn.Module | None:
        """The learned reward network `(obs, action) -> [B]`, or None for fixed-reward agents."""
        return None

    def reference_demonstrations(self) -> Demonstrations | None:
        """The demonstrations `learned_reward` was learned from (their true rewards measure
        it: `eval/reward_corr_demos`), or None."""
        return None

    def save_reward(self, path: str | Path) -> Path | None:
        """Write the learned reward to `path` (reward.pt); None when there is none."""
        return None

    def check_q_gradients(self, rollouts: list[tuple[Tensor, Tensor]]) -> dict[str, float]:
        """The learned Eq. 7 direction against Monte Carlo on learner `rollouts`."""
        raise CapabilityError(
            f"algo={self.name} learns no Q-gradients (the Monte Carlo check is for algo=gac)"
        )

    @property
    def has_q_gradients(self) -> bool:
        """Whether `check_q_gradients` is implemented."""
        return type(self).check_q_gradients is not Agent.check_q_gradients
