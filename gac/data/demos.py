"""Demonstration files: expert rollouts saved, loaded and validated (schema version 1).

A file is a `torch.save`d dict, written atomically and read with `weights_only=True`:

| key | type / shape | meaning |
| --- | --- | --- |
| `format` | str `"gac.demonstrations"` | identifies the file |
| `version` | int `1` | schema version |
| `env_name` | str | env config name, e.g. `cartpole_swingup` |
| `obs` | float32 / uint8 `[N, *obs]` | observation x_t |
| `action` | float32 `[N, A]` | expert action a_t (deterministic, in [-1, 1]) |
| `reward` | float32 `[N]` | true environment reward r_t |
| `next_obs` | like `obs` | x_{t+1} |
| `next_action` | float32 `[N, A]` | expert action at x_{t+1} (also at episode end) |
| `discount` | float32 `[N]` | 1, or 0 at a true terminal (time limits are 1) |
| `episode_lengths` | int64 `[E]` | transitions per episode, in order; sum N |
| `episode_returns` | float64 `[E]` | undiscounted true return of each episode |
| `metadata` | dict of str/int/float/bool | e.g. action_repeat, from_pixels, source run |

Episode e holds transitions `[sum(lengths[:e]), sum(lengths[:e+1]))`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import torch

from gac.data.batches import TransitionBatch
from gac.errors import UserError
from gac.run.checkpoint import save_checkpoint

FORMAT = "gac.demonstrations"
VERSION = 1
_ARRAY_KEYS = ("obs", "action", "reward", "next_obs", "next_action", "discount")


DEMO_SELECTIONS = ("first", "random")  # which k of a file's episodes a run imitates


class DemonstrationsError(UserError, ValueError):
    """A demonstrations file is missing, corrupt, or does not match what the caller expects
    (a user error for the `gac-*` commands; still a ValueError for library callers)."""


class Demonstrations(NamedTuple):
    """Expert transitions of E episodes, N transitions in all (see the module table)."""

    env_name: str
    obs: torch.Tensor  # [N, *obs_shape]
    action: torch.Tensor  # [N, A]
    reward: torch.Tensor  # [N]
    next_obs: torch.Tensor  # [N, *obs_shape]
    next_action: torch.Tensor  # [N, A]
    discount: torch.Tensor  # [N]
    episode_lengths: torch.Tensor  # [E] int64
    episode_returns: torch.Tensor  # [E] float64
    metadata: dict[str, Any]

    @property
    def num_episodes(self) -> int:
        return int(self.episode_lengths.numel())

    @property
    def num_transitions(self) -> int:  # (not __len__: a NamedTuple's len is its field count)
        return int(self.action.shape[0])

    def first(self, num_episodes: int) -> Demonstrations:
        """The first `num_episodes` episodes (the paper's 'k demonstrations')."""
        if not 1 <= num_episodes <= self.num_episodes:
            raise DemonstrationsError(
                f"asked for {num_episodes} episodes; the file holds {self.num_episodes}"
            )
        n = int(self.episode_lengths[:num_episodes].sum())
        return self._replace(
            **{k: getattr(self, k)[:n] for k in _ARRAY_KEYS},
            episode_lengths=self.episode_lengths[:num_episodes],
            episode_returns=self.episode_returns[:num_episodes],
        )

    def episodes(self, which: list[int]) -> Demonstrations:
        """The episodes at indices `which` (in that order)."""
        if not which or not all(0 <= i < self.num_episodes for i in which):
            raise DemonstrationsError(
                f"episodes {which} are not a non-empty choice among {self.num_episodes}"
            )
        ends = torch.cumsum(self.episode_lengths, 0)
        starts = ends - self.episode_lengths
        rows = torch.cat([torch.arange(int(starts[i]), int(ends[i])) for i in which])
        pick = torch.as_tensor(which, dtype=torch.long)
        return self._replace(
            **{k: getattr(self, k)[rows] for k in _ARRAY_KEYS},
            episode_lengths=self.episode_lengths[pick],
            episode_returns=self.episode_returns[pick],
        )

    def choose(self, num_episodes: int, selection: str = "first", seed: int = 0) -> Demonstrations:
        """k episodes: the first k (`selection="first"`, the paper's 'k demonstrations') or k
        drawn without replacement by `seed` (`"random"`, as the authors draw them per seed),
        kept in file order."""
        if selection not in DEMO_SELECTIONS:
            raise DemonstrationsError(
                f"demo_selection must be one of {', '.join(DEMO_SELECTIONS)}; got {selection!r}"
            )
        if selection == "first":
            return self.first(num_episodes)
        if not 1 <= num_episodes <= self.num_episodes:
            raise DemonstrationsError(
                f"asked for {num_episodes} episodes; the file holds {self.num_episodes}"
            )
        rng = np.random.default_rng(int(seed))
        which = sorted(rng.choice(self.num_episodes, size=num_episodes, replace=False).tolist())
        return self.episodes(which)

    def batch(
        self, idx: np.ndarray | None = None, device: torch.device | str = "cpu"
    ) -> TransitionBatch:
        """All transitions (or those at `idx`) as a `TransitionBatch` with `next_action`."""
        pick = slice(None) if idx is None else torch.as_tensor(idx, dtype=torch.long)
        return TransitionBatch(
            obs=self.obs[pick].to(device).float(),
            action=self.action[pick].to(device),
            reward=self.reward[pick].to(device).unsqueeze(-1),
            next_obs=self.next_obs[pick].to(device).float(),
            discount=self.discount[pick].to(device).unsqueeze(-1),
            next_action=self.next_action[pick].to(device),
        )

    def sample(
        self, batch_size: int, rng: np.random.Generator, device: torch.device | str = "cpu"
    ) -> TransitionBatch:
        """`batch_size` transitions drawn uniformly with replacement."""
        return self.batch(rng.integers(0, self.num_transitions, size=batch_size), device)


def save_demonstrations(path: str | Path, demos: Demonstrations) -> Path:
    """Validate `demos` and write it to `path` atomically; returns the path."""
    validate(demos, source="demonstrations to save")
    state = {"format": FORMAT, "version": VERSION, **demos._asdict()}
    path = Path(path)
    save_checkpoint(path, state)
    return path


def load_demonstrations(
    path: str | Path,
    env_name: str | None = None,
    obs_shape: tuple[int, ...] | None = None,
    action_dim: int | None = None,
    num_episodes: int | None = None,
    selection: str = "first",
    seed: int = 0,
) -> Demonstrations:
    """Load and validate a demonstrations file; optionally check env, shapes and keep k episodes
    (`Demonstrations.choose`: the first k, or k drawn by `seed` with `selection="random"`).

    Raises `DemonstrationsError` naming the file for a missing, corrupt or mismatched file.
    """
    path = Path(path)
    if not path.is_file():
        raise DemonstrationsError(f"demonstrations file not found: {path}")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated zip, not a torch file, pickled objects, ...
        raise DemonstrationsError(f"{path} is not a readable demonstrations file: {exc}") from exc
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise DemonstrationsError(f"{path} is not a gac demonstrations file (no format={FORMAT!r})")
    if state.get("version") != VERSION:
        raise DemonstrationsError(
            f"{path} has schema version {state.get('version')}, expected {VERSION}"
        )
    missing = [k for k in Demonstrations._fields if k not in state]
    if missing:
        raise DemonstrationsError(f"{path} is missing field(s): {', '.join(missing)}")
    demos = Demonstrations(**{k: state[k] for k in Demonstrations._fields})
    validate(demos, source=str(path))
    if env_name is not None and demos.env_name != env_name:
        raise DemonstrationsError(
            f"{path} holds demonstrations of {demos.env_name!r}, not {env_name!r}"
        )
    if obs_shape is not None and tuple(demos.obs.shape[1:]) != tuple(obs_shape):
        raise DemonstrationsError(
            f"{path} has observations of shape {tuple(demos.obs.shape[1:])}, "
            f"expected {tuple(obs_shape)}"
        )
    if action_dim is not None and demos.action.shape[1] != action_dim:
        raise DemonstrationsError(
            f"{path} has {demos.action.shape[1]}-dimensional actions, expected {action_dim}"
        )
    if num_episodes is not None:
        demos = demos.choose(int(num_episodes), selection, seed)
    return demos


def validate(demos: Demonstrations, source: str) -> None:
    """Check types, shapes and episode bookkeeping; raises `DemonstrationsError` naming `source`."""

    def fail(problem: str) -> None:
        raise DemonstrationsError(f"{source}: {problem}")

    if not isinstance(demos.env_name, str) or not demos.env_name:
        fail("env_name must be a non-empty string")
    for k in (*_ARRAY_KEYS, "episode_lengths", "episode_returns"):
        if not isinstance(getattr(demos, k), torch.Tensor):
            fail(f"field {k!r} must be a tensor, got {type(getattr(demos, k)).__name__}")
    n = demos.action.shape[0] if demos.action.dim() == 2 else -1
    if n <= 0:
        fail(f"action must be [N, A] with N > 0, got shape {tuple(demos.action.shape)}")
    if demos.obs.dim() < 2 or demos.obs.shape[0] != n:
        fail(f"obs has shape {tuple(demos.obs.shape)}, expected [{n}, *obs_shape]")
    if demos.next_obs.shape != demos.obs.shape:
        fail(f"next_obs shape {tuple(demos.next_obs.shape)} != obs {tuple(demos.obs.shape)}")
    if demos.next_action.shape != demos.action.shape:
        fail(f"next_action {tuple(demos.next_action.shape)} != action {tuple(demos.action.shape)}")
    for k in ("reward", "discount"):
        if getattr(demos, k).shape != (n,):
            fail(f"{k} has shape {tuple(getattr(demos, k).shape)}, expected ({n},)")
    for k in _ARRAY_KEYS:
        if getattr(demos, k).is_floating_point() and not torch.isfinite(getattr(demos, k)).all():
            fail(f"{k} holds non-finite values")
    for k in ("action", "next_action"):  # every gac env acts in [-1, 1] (gac.envs.dmc checks)
        worst = float(getattr(demos, k).abs().max()) if getattr(demos, k).numel() else 0.0
        if worst > 1.0:
            fail(f"{k} lies outside the action spec [-1, 1] (|{k}| up to {worst:.4g})")
    lengths, returns = demos.episode_lengths, demos.episode_returns
    if returns.is_floating_point() and not torch.isfinite(returns).all():
        fail("episode_returns holds non-finite values")
    if lengths.dim() != 1 or lengths.numel() == 0 or returns.shape != lengths.shape:
        fail(f"episode_lengths {tuple(lengths.shape)} / returns {tuple(returns.shape)} mismatch")
    if (lengths <= 0).any() or int(lengths.sum()) != n:
        fail(f"episode_lengths sum to {int(lengths.sum())}, but there are {n} transitions")
    if not isinstance(demos.metadata, dict):
        fail("metadata must be a dict")
