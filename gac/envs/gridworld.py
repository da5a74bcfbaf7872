"""A small stochastic gridworld with a linear reward: the embedded default of `gac-train`.

Cells are coloured by one of `num_colors` terrain types (seeded); the reward of being in a cell is
theta[color] plus theta[-1] at the goal cell, for every action (a state-only linear reward, d =
num_colors + 1). Actions: up, down, left, right, stay; with probability `slip` the move is replaced
by a uniformly random one of the five. Moves into walls stay put.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from gac.tabular import LinearReward, TabularMDP
from gac.tabular.problem import TabularProblem, make_problem

MOVES = np.array([(-1, 0), (1, 0), (0, -1), (0, 1), (0, 0)])  # up, down, left, right, stay


def make_gridworld(
    size: int = 8,
    slip: float = 0.1,
    num_colors: int = 3,
    gamma: float = 0.9,
    horizon: int | None = None,
    theta_true: list[float] | None = None,
    seed: int = 0,
) -> TabularProblem:
    """Build the gridworld. Start: uniform over the left column; goal: bottom-right corner.
    Parameters: `color_0`, ..., `color_<num_colors - 1>`, `goal`."""
    if size < 2:
        raise ValueError(f"size must be >= 2, got {size}")
    if not 0.0 <= slip <= 1.0:
        raise ValueError(f"slip must be in [0, 1], got {slip}")
    rng = np.random.default_rng(seed)
    S, A = size * size, len(MOVES)
    colors = rng.integers(num_colors, size=(size, size))

    rows, cols, probs = [], [], []
    for x in range(S):
        i, j = divmod(x, size)
        dest = [
            min(max(i + di, 0), size - 1) * size + min(max(j + dj, 0), size - 1) for di, dj in MOVES
        ]
        for a in range(A):
            p = np.full(A, slip / A)
            p[a] += 1.0 - slip
            for k in range(A):
                rows.append(x * A + a)
                cols.append(dest[k])
                probs.append(p[k])
    P = sp.csr_matrix((probs, (rows, cols)), shape=(S * A, S))  # duplicates are summed

    initial = np.zeros(S)
    initial[np.arange(size) * size] = 1.0 / size
    features = np.zeros((S, A, num_colors + 1))
    features[np.arange(S), :, colors.reshape(-1)] = 1.0
    features[S - 1, :, num_colors] = 1.0
    if theta_true is None:
        theta = np.concatenate([np.linspace(0.0, -1.0, num_colors), [2.0]])
    else:
        theta = np.asarray(theta_true, dtype=np.float64)
        if theta.shape != (num_colors + 1,):
            raise ValueError(f"theta_true must have {num_colors + 1} entries, got {theta.shape}")
    mdp = TabularMDP(P, initial, gamma, horizon)
    names = [f"color_{c}" for c in range(num_colors)] + ["goal"]
    return make_problem(mdp, LinearReward(features), names, theta)
