"""Parametric rewards r_theta over a tabular MDP: values (S, A) and Jacobian (S, A, d) at theta.

Any object with `dim`, `values(theta)` and `jacobian(theta)` works as a reward (the `Reward`
protocol); nonlinear rewards only need their exact Jacobian (Theorem 1 holds for any smooth r_theta).
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np
import torch


@runtime_checkable
class Reward(Protocol):
    """r_theta on a tabular MDP."""

    dim: int

    def values(self, theta: np.ndarray) -> np.ndarray:
        """r_theta[x, a], shape (S, A)."""
        ...

    def jacobian(self, theta: np.ndarray) -> np.ndarray:
        """d r_theta[x, a] / d theta[k], shape (S, A, d)."""
        ...


def _check_theta(theta: np.ndarray, dim: int) -> np.ndarray:
    theta = np.asarray(theta, dtype=np.float64)
    if theta.shape != (dim,):
        raise ValueError(f"theta must have shape ({dim},), got {theta.shape}")
    return theta


class LinearReward:
    """r_theta(x, a) = phi(x, a) . theta with features phi of shape (S, A, d)."""

    def __init__(self, features: np.ndarray) -> None:
        features = np.asarray(features, dtype=np.float64)
        if features.ndim != 3:
            raise ValueError(f"features must have shape (S, A, d), got {features.shape}")
        self.features = features
        self.dim = features.shape[2]

    def values(self, theta: np.ndarray) -> np.ndarray:
        return self.features @ _check_theta(theta, self.dim)

    def jacobian(self, theta: np.ndarray) -> np.ndarray:
        _check_theta(theta, self.dim)
        return self.features


def tabular_reward(num_states: int, num_actions: int) -> LinearReward:
    """The tabular reward r_theta(x, a) = theta[x * A + a] (one-hot features, d = S * A)."""
    n = num_states * num_actions
    return LinearReward(np.eye(n).reshape(num_states, num_actions, n))


class TorchReward:
    """A reward given as a torch function `fn(theta: Tensor[d]) -> Tensor[S, A]`.

    The Jacobian comes from `torch.func.jacfwd` (forward mode: d passes, cheap for small d) in
    float64; use it for nonlinear rewards whose Jacobian you do not want to write by hand.
    """

    def __init__(self, fn: Callable[[torch.Tensor], torch.Tensor], dim: int) -> None:
        self.fn = fn
        self.dim = int(dim)

    def _theta(self, theta: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(_check_theta(theta, self.dim), dtype=torch.float64)

    def values(self, theta: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.fn(self._theta(theta)).double().numpy()

    def jacobian(self, theta: np.ndarray) -> np.ndarray:
        return torch.func.jacfwd(self.fn)(self._theta(theta)).double().numpy()


class ModuleReward(TorchReward):
    """A torch module reward `module(inputs) -> [S*A]` (or [S, A]) with theta = its flat parameters.

    `inputs` are the module's inputs for every state-action, rows ordered `x * A + a` (e.g. one-hot
    state and action concatenated). theta follows `torch.nn.utils.parameters_to_vector` order.
    """

    def __init__(
        self, module: torch.nn.Module, inputs: torch.Tensor, num_states: int, num_actions: int
    ):
        self.module = copy.deepcopy(module).double()  # the caller's module stays as it was
        self.inputs = inputs.double()
        self.shapes = {name: p.shape for name, p in module.named_parameters()}
        self.num_states, self.num_actions = num_states, num_actions
        dim = sum(p.numel() for p in module.parameters())
        super().__init__(self._forward, dim)

    def _forward(self, theta: torch.Tensor) -> torch.Tensor:
        params, offset = {}, 0
        for name, shape in self.shapes.items():
            n = int(np.prod(shape))
            params[name] = theta[offset : offset + n].reshape(shape)
            offset += n
        out = torch.func.functional_call(self.module, params, (self.inputs,))
        return out.reshape(self.num_states, self.num_actions)

    def initial_theta(self) -> np.ndarray:
        """The module's current parameters as theta."""
        return torch.nn.utils.parameters_to_vector(self.module.parameters()).detach().numpy().copy()
