"""Tabular demonstrations: trajectories of (state, action) indices, sampling and log-likelihood."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gac.tabular.mdp import TabularMDP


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

    def save(self, path) -> None:
        np.savez(path, states=self.states, actions=self.actions)

    @classmethod
    def load(cls, path) -> Demonstrations:
        try:
            with np.load(path) as data:
                return cls(states=data["states"], actions=data["actions"])
        except (OSError, KeyError, ValueError) as exc:
            raise ValueError(f"cannot read tabular demonstrations from {path}: {exc}") from exc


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
