"""Soft (MaxEnt) value iteration, Eq. 2, and the soft-optimal policy.

Index convention for finite horizons (the paper's backward indexing): `Q[t, x, a]`, t = 0..T is the
number of environment steps remaining, `Q[0] = r`, and `Q[t] = r + gamma P logsumexp(Q[t-1])`.
"""

from __future__ import annotations

import numpy as np

from gac.tabular.linalg import solve_discounted
from gac.tabular.mdp import TabularMDP
from gac.tabular.rewards import Reward


class ConvergenceError(RuntimeError):
    """An iterative solve did not reach its tolerance."""


def _shifted(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(peak, q - peak, log sum_a exp(q - peak)) with peak the row max: the stable pieces of
    logsumexp and log-softmax. Plain NumPy: scipy.special's array-API dispatch costs
    milliseconds per call on the small arrays of these loops. An all -inf row gives -inf; a
    +inf entry gives NaN, so a diverged Q stays visibly non-finite."""
    peak = np.max(q, axis=-1, keepdims=True)
    peak = np.where(peak == -np.inf, 0.0, peak)
    shifted = q - peak
    return peak, shifted, np.log(np.sum(np.exp(shifted), axis=-1, keepdims=True))


def soft_value(q: np.ndarray) -> np.ndarray:
    """V(x) = log sum_a exp Q(x, a); works on (..., S, A)."""
    peak, _, log_sum = _shifted(q)
    return (peak + log_sum)[..., 0]


def soft_policy(q: np.ndarray) -> np.ndarray:
    """pi(a|x) = softmax_a Q(x, a); row-stochastic, same shape as q ((S, A) or (T+1, S, A))."""
    return np.exp(log_soft_policy(q))


def log_soft_policy(q: np.ndarray) -> np.ndarray:
    """log pi(a|x) = Q(x, a) - logsumexp_a Q(x, a), computed as (Q - max) - log sum exp(Q - max)
    so that huge Q-values keep their differences."""
    _, shifted, log_sum = _shifted(q)
    return shifted - log_sum


def soft_bellman(mdp: TabularMDP, r: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The soft Bellman optimality operator T_H (Eq. 2): r + gamma E_{x'}[logsumexp Q(x', .)]."""
    return r + mdp.gamma * mdp.next_expectation(soft_value(q))


def soft_q_values(
    mdp: TabularMDP,
    r: np.ndarray,
    tol: float = 1e-10,
    max_iter: int = 100,
) -> np.ndarray:
    """Optimal soft Q-values for a reward given by its values `r` of shape (S, A).

    Finite horizon: T applications of Eq. 2 from Q[0] = r; returns Q[t, x, a] of shape (T+1, S, A).
    Infinite horizon: the fixed point of Eq. 2, found by soft policy iteration (Newton's method on
    the soft Bellman equation: evaluate softmax(Q) exactly by a linear solve, improve, repeat), which
    converges quadratically; returns Q[x, a] with max |T_H Q - Q| <= tol.
    """
    r = np.asarray(r, dtype=np.float64)
    if r.shape != (mdp.num_states, mdp.num_actions):
        raise ValueError(
            f"reward values must have shape (S, A)={mdp.num_states, mdp.num_actions}, got {r.shape}"
        )
    if mdp.finite:
        q = np.empty((mdp.horizon + 1, *r.shape))
        q[0] = r
        for t in range(1, mdp.horizon + 1):
            q[t] = soft_bellman(mdp, r, q[t - 1])
        return q

    q = r / (1.0 - mdp.gamma)  # any start converges; this one has the right scale
    v = None
    for _ in range(max_iter):
        pi = soft_policy(q)
        entropy_reward = np.sum(pi * (r - log_soft_policy(q)), axis=1)
        v = solve_discounted(mdp.state_transition(pi), entropy_reward, mdp.gamma, x0=v)
        q_new = r + mdp.gamma * mdp.next_expectation(v)
        if np.max(np.abs(q_new - q)) <= tol:
            q = q_new
            break
        q = q_new
    residual = np.max(np.abs(soft_bellman(mdp, r, q) - q))
    if residual > 10 * tol * max(1.0, np.max(np.abs(q))):
        raise ConvergenceError(
            f"soft value iteration did not converge: Bellman residual {residual:.3g}"
        )
    return q


def soft_q(mdp: TabularMDP, reward: Reward, theta: np.ndarray, tol: float = 1e-10) -> np.ndarray:
    """Soft-optimal Q-values for r_theta (Eq. 2): Q[x, a], or Q[t, x, a] for a finite horizon."""
    return soft_q_values(mdp, reward.values(theta), tol=tol)
