"""Small random MDPs and rewards shared by the tabular tests."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import torch

from gac.tabular import LinearReward, TabularMDP, TorchReward


def central_differences(fn, theta, eps=1e-6):
    """d fn / d theta by central differences: the last axis indexes theta."""
    cols = [(fn(theta + eps * e) - fn(theta - eps * e)) / (2 * eps) for e in np.eye(theta.size)]
    return np.stack(cols, axis=-1)


def random_transitions(rng: np.random.Generator, S: int, A: int) -> np.ndarray:
    P = rng.random((S, A, S)) ** 4  # peaked rows, some near-zero entries
    return P / P.sum(axis=-1, keepdims=True)


def make_mdp(seed: int, S: int = 6, A: int = 3, gamma: float = 0.8, horizon=None, sparse=False):
    rng = np.random.default_rng(seed)
    P = random_transitions(rng, S, A)
    p0 = rng.random(S)
    p0 /= p0.sum()
    transitions = sp.csr_matrix(P.reshape(S * A, S)) if sparse else P
    return TabularMDP(transitions, p0, gamma, horizon)


def nonlinear_reward(seed: int, S: int, A: int, d: int = 3) -> TorchReward:
    """r_theta(x, a) = exp(phi . theta) * 0.5 + tanh(psi . theta): nonlinear in theta."""
    g = torch.Generator().manual_seed(seed)
    phi = torch.randn(S, A, d, generator=g, dtype=torch.float64) * 0.5
    psi = torch.randn(S, A, d, generator=g, dtype=torch.float64)
    return TorchReward(lambda th: 0.5 * torch.exp(phi @ th) + torch.tanh(psi @ th), d)


def linear_reward(seed: int, S: int, A: int, d: int = 4) -> LinearReward:
    return LinearReward(np.random.default_rng(seed + 100).normal(size=(S, A, d)))


@pytest.fixture(params=["dense", "sparse"])
def sparse(request) -> bool:
    return request.param == "sparse"


@pytest.fixture(params=[None, 6], ids=["infinite", "finite"])
def horizon(request):
    return request.param
