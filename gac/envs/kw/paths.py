"""Rewards and reward gradients along a fixed set of trajectories (demonstrations or samples).

Designs are built once per (period, type) group of rows, so re-evaluating r_theta or
sum_k w_k d r / d theta along the same paths for a new theta costs a few small matrix products.
"""

from __future__ import annotations

import numpy as np

from gac.envs.kw.params import NUM_ACTIONS
from gac.envs.kw.reward import Design
from gac.envs.kw.simulate import Demos
from gac.envs.kw.solve import KWModel


class PathRewards:
    """r_theta and d r / d theta at every (agent, period) of `paths` (N agents, T periods)."""

    def __init__(self, model: KWModel, paths: Demos) -> None:
        self.model = model
        self.shape = paths.state.shape
        self.groups: list[tuple[np.ndarray, int, np.ndarray, Design]] = []
        n, t = self.shape
        for k in range(t):
            for tau in np.unique(paths.type_id):
                agents = np.flatnonzero(paths.type_id == tau)
                states = model.space.periods[k].states[paths.state[agents, k]]
                design = model.reward.design(states, k)
                onehot = np.eye(NUM_ACTIONS)[paths.action[agents, k]]
                self.groups.append((agents * t + k, int(tau), onehot, design))

    def values(self, theta: np.ndarray) -> np.ndarray:
        """r_theta(s_ik, a_ik), (N, T)."""
        out = np.zeros(self.shape[0] * self.shape[1])
        for rows, tau, onehot, design in self.groups:
            out[rows] = (self.model.reward.values(theta, design, tau) * onehot).sum(axis=1)
        return out.reshape(self.shape)

    def gradient(self, theta: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """sum_{i,k} weights[i, k] * d r(s_ik, a_ik) / d theta, (d,)."""
        flat = np.asarray(weights, dtype=np.float64).reshape(-1)
        out = np.zeros(self.model.num_params)
        for rows, tau, onehot, design in self.groups:
            w = onehot * flat[rows, None]
            out += self.model.reward.contract(theta, design, tau, w).sum(axis=0)
        return out


def discount_weights(horizon: int, delta: float) -> np.ndarray:
    """delta^k for k = 0..T-1, (T,)."""
    return delta ** np.arange(horizon)
