"""Tabular demonstrations: trajectories of (state, action) indices, their files (.npz, .csv),
sampling and log-likelihood."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gac.run.checkpoint import atomic_write, atomic_write_text
from gac.tabular.mdp import TabularMDP

CSV_COLUMNS = ("trajectory", "step", "state", "action")  # one row per decision


@dataclass(frozen=True)
class Demonstrations:
    """N trajectories of equal length L: `states[n, k]`, `actions[n, k]` (forward time k).

    For a finite horizon T, L = T + 1 and action k was drawn from pi_{T-k} (T - k steps remaining).
    """

    states: np.ndarray  # (N, L) int
    actions: np.ndarray  # (N, L) int

    def __post_init__(self) -> None:
        s, a = np.asarray(self.states), np.asarray(self.actions)
        if s.ndim != 2 or s.shape != a.shape:
            raise ValueError(f"states and actions must both be (N, L); got {s.shape} and {a.shape}")
        if s.shape[0] == 0 or s.shape[1] == 0:
            raise ValueError("demonstrations are empty")
        if not (np.issubdtype(s.dtype, np.integer) and np.issubdtype(a.dtype, np.integer)):
            raise ValueError("states and actions must be integer indices")

    @property
    def num_trajectories(self) -> int:
        return int(self.states.shape[0])

    @property
    def length(self) -> int:
        return int(self.states.shape[1])

    def validate(self, mdp: TabularMDP) -> None:
        """Raise ValueError if indices fall outside the MDP or the length mismatches the horizon."""
        if self.states.min() < 0 or self.states.max() >= mdp.num_states:
            raise ValueError(f"demonstration states must lie in [0, {mdp.num_states})")
        if self.actions.min() < 0 or self.actions.max() >= mdp.num_actions:
            raise ValueError(f"demonstration actions must lie in [0, {mdp.num_actions})")
        if mdp.finite and self.length != mdp.horizon + 1:
            raise ValueError(
                f"finite-horizon demonstrations need length T+1={mdp.horizon + 1}, got {self.length}"
            )

    def save(self, path: str | os.PathLike) -> None:
        """Write `.npz` (states, actions) or, for a `.csv` path, one row per decision with the
        columns `CSV_COLUMNS`; atomically (a temporary file renamed)."""
        path = Path(path)
        if path.suffix != ".csv":
            atomic_write(path, lambda f: np.savez(f, states=self.states, actions=self.actions))
            return
        n, length = self.states.shape
        rows = np.stack(
            [np.repeat(np.arange(n), length), np.tile(np.arange(length), n),
             self.states.reshape(-1), self.actions.reshape(-1)], axis=1,
        )  # fmt: skip
        text = ",".join(CSV_COLUMNS) + "\n" + "".join(",".join(map(str, r)) + "\n" for r in rows)
        atomic_write_text(path, text)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Demonstrations:
        """Read `.npz` (states, actions: (N, L) integer arrays) or `.csv` (a header naming
        `CSV_COLUMNS`, one row per decision; every trajectory has steps 0..L-1, the same L);
        ValueError naming the file and the problem."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"tabular demonstrations file {path} not found")
        try:
            if path.suffix == ".csv":
                return cls._from_csv(path)
            with np.load(path, allow_pickle=False) as data:
                return cls(states=data["states"], actions=data["actions"])
        except (OSError, KeyError, ValueError, EOFError) as exc:
            raise ValueError(f"cannot read tabular demonstrations from {path}: {exc}") from exc

    @classmethod
    def _from_csv(cls, path: Path) -> Demonstrations:
        lines = path.read_text().splitlines()
        header = [c.strip() for c in lines[0].split(",")] if lines else []
        missing = [c for c in CSV_COLUMNS if c not in header]
        if missing:
            raise ValueError(f"the header lacks the column(s) {missing} (it has {header})")
        rows = [line for line in lines[1:] if line.strip()]
        if not rows:
            raise ValueError("no rows")
        columns = [header.index(c) for c in CSV_COLUMNS]  # other columns are ignored
        table = np.loadtxt(rows, delimiter=",", ndmin=2, usecols=columns)
        if not np.all(table == np.round(table)):
            raise ValueError(f"the columns {list(CSV_COLUMNS)} must hold integers")
        traj, step, state, action = table.astype(np.int64).T
        ids, inverse = np.unique(traj, return_inverse=True)
        counts = np.bincount(inverse)
        if counts.min() != counts.max():
            short = ids[np.argmin(counts)]
            raise ValueError(
                f"trajectories must have equal lengths: trajectory {short} has {counts.min()} "
                f"rows, another {counts.max()}"
            )
        length = int(counts[0])
        order = np.lexsort((step, inverse))  # by trajectory, then step
        steps = step[order].reshape(len(ids), length)
        if not np.all(steps == np.arange(length)):
            bad = ids[np.flatnonzero(np.any(steps != np.arange(length), axis=1))[0]]
            raise ValueError(f"trajectory {bad}: steps must be 0..{length - 1}, each once")
        shape = (len(ids), length)
        return cls(states=state[order].reshape(shape), actions=action[order].reshape(shape))


def sample_demonstrations(
    mdp: TabularMDP,
    policy: np.ndarray,
    num_trajectories: int,
    rng: np.random.Generator,
    length: int | None = None,
) -> Demonstrations:
    """Roll `policy` out from P_0. Finite horizon: length T+1 with policy[T-k] at step k."""
    if mdp.finite:
        length = mdp.horizon + 1
    elif length is None:
        raise ValueError("infinite-horizon sampling needs a trajectory length")
    S, A = mdp.num_states, mdp.num_actions
    P = mdp.P
    states = np.empty((num_trajectories, length), dtype=np.int64)
    actions = np.empty((num_trajectories, length), dtype=np.int64)
    x = rng.choice(S, size=num_trajectories, p=mdp.initial)
    for k in range(length):
        pi = policy[mdp.horizon - k] if mdp.finite else policy
        a = _sample_rows(pi[x], rng)
        states[:, k], actions[:, k] = x, a
        if k + 1 < length:
            rows = P[x * A + a].toarray()
            x = _sample_rows(rows, rng)
    return Demonstrations(states, actions)


def _sample_rows(probs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One categorical sample per row of `probs` (N, K)."""
    cdf = np.cumsum(probs, axis=1)
    u = rng.random(probs.shape[0]) * cdf[:, -1]
    return np.minimum((cdf < u[:, None]).sum(axis=1), probs.shape[1] - 1)


def discount_weights(mdp: TabularMDP, length: int, discounted: bool = True) -> np.ndarray:
    """gamma^k for k = 0..L-1 (ones when `discounted` is False)."""
    return mdp.gamma ** np.arange(length) if discounted else np.ones(length)


def demo_log_likelihood(
    mdp: TabularMDP, log_policy: np.ndarray, demos: Demonstrations, discounted: bool = True
) -> float:
    """Mean over trajectories of sum_k w_k log pi_{T-k}(a_k|x_k), w_k = gamma^k (or 1).

    The discounted form is the objective whose gradient Theorem 2 gives; the undiscounted one is
    the plain likelihood of the decisions. Dynamics terms do not depend on theta and are omitted.
    """
    demos.validate(mdp)
    w = discount_weights(mdp, demos.length, discounted)
    return float(np.mean(along_demonstrations(mdp, log_policy, demos) @ w))


def along_demonstrations(mdp: TabularMDP, values: np.ndarray, demos: Demonstrations) -> np.ndarray:
    """values[x_k, a_k, ...] (infinite horizon) or values[T - k, x_k, a_k, ...] (finite) for every
    demonstration step: shape (N, L, ...)."""
    if mdp.finite:
        t = mdp.horizon - np.arange(demos.length)
        return values[t[None, :], demos.states, demos.actions]
    return values[demos.states, demos.actions]
