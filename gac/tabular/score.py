"""Q-gradients and Bellman scores: the score operator (Def. 2), score iteration (Algorithm 1),
Theorem 1, and the Bellman score of Eq. 3.

Shapes: reward Jacobian J = grad_theta r of shape (S, A, d); Q-gradients G of shape (S, A, d)
(infinite horizon) or G[t, x, a, :] of shape (T+1, S, A, d), t = steps remaining (finite horizon).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gac.tabular.linalg import solve_discounted
from gac.tabular.mdp import TabularMDP, check_policy
from gac.tabular.rewards import Reward
from gac.tabular.soft_vi import ConvergenceError, soft_policy, soft_q


def score_operator(
    mdp: TabularMDP, jac: np.ndarray, policy: np.ndarray, g: np.ndarray
) -> np.ndarray:
    """The Bellman score operator of Definition 2: G_{pi,theta} g = grad r + gamma P_pi g.

    `(P_pi g)(x, a) = sum_{x'} P(x'|x, a) sum_{a'} pi(a'|x') g(x', a')`.
    """
    next_mean = np.einsum("sa,sad->sd", policy, g)
    return jac + mdp.gamma * mdp.next_expectation(next_mean)


def policy_q_gradient(
    mdp: TabularMDP,
    jac: np.ndarray,
    policy: np.ndarray,
    method: str = "solve",
    times: Sequence[int] | None = None,
    tol: float = 1e-12,
    max_iter: int = 100_000,
) -> np.ndarray:
    """Q-gradient of a fixed policy: the fixed point of G = grad r + gamma P_pi G (Theorem 1).

    Args:
        jac: reward Jacobian grad_theta r, (S, A, d).
        policy: (S, A) for infinite horizon, or (T+1, S, A) with policy[t] used with t steps left.
        method: infinite horizon only. "solve": the direct linear solve of (I - gamma P_pi) G = J,
            done in state space, (I - gamma M_pi) Gbar = Pi J, then G = J + gamma P Gbar;
            "iteration": score iteration (Algorithm 1), repeated application of the score operator
            until max |G_new - G| <= tol.
        times: finite horizon only; which t to return (default all, in order). Only the current
            G_t is held in memory, so `times=[T]` needs O(S A d) memory.

    Returns:
        G (S, A, d), or G[t] stacked for `times`, shape (len(times), S, A, d).
    """
    S, A = mdp.num_states, mdp.num_actions
    if jac.ndim != 3 or jac.shape[:2] != (S, A):
        raise ValueError(
            f"reward Jacobian must have shape (S, A, d)=({S}, {A}, d), got {jac.shape}"
        )
    if mdp.finite:
        return _finite_q_gradient(mdp, jac, policy, times)
    check_policy(policy, S, A)
    if method == "solve":
        jbar = np.einsum("sa,sad->sd", policy, jac)
        gbar = solve_discounted(mdp.state_transition(policy), jbar, mdp.gamma)
        g = mdp.next_expectation(gbar)  # a fresh (S, A, d) array: built up in place
        g *= mdp.gamma
        g += jac
        return g
    if method == "iteration":
        g = jac.copy()
        for _ in range(max_iter):
            g_new = score_operator(mdp, jac, policy, g)
            if np.max(np.abs(g_new - g)) <= tol:
                return g_new
            g = g_new
        raise ConvergenceError(f"score iteration did not converge in {max_iter} iterations")
    raise ValueError(f"unknown method {method!r}; choose 'solve' or 'iteration'")


def _finite_q_gradient(
    mdp: TabularMDP, jac: np.ndarray, policy: np.ndarray, times: Sequence[int] | None
) -> np.ndarray:
    """G_0 = J, G_t = J + gamma P_{pi_{t-1}} G_{t-1} (Theorem 1, finite horizon)."""
    T = mdp.horizon
    if policy.shape != (T + 1, mdp.num_states, mdp.num_actions):
        raise ValueError(f"finite-horizon policy must have shape (T+1, S, A), got {policy.shape}")
    wanted = list(range(T + 1)) if times is None else [int(t) for t in times]
    if any(t < 0 or t > T for t in wanted):
        raise ValueError(f"times must lie in [0, {T}], got {wanted}")
    out = np.empty((len(wanted), *jac.shape), dtype=jac.dtype)
    g = jac
    for t in range(max(wanted) + 1):
        if t > 0:
            g = score_operator(mdp, jac, policy[t - 1], g)
        for i, w in enumerate(wanted):
            if w == t:
                out[i] = g
    return out


def q_gradient(
    mdp: TabularMDP,
    reward: Reward,
    theta: np.ndarray,
    method: str = "solve",
    times: Sequence[int] | None = None,
    dtype: type = np.float64,
) -> np.ndarray:
    """The Q-gradient grad_theta Q^soft_theta of the soft-optimal policy (Theorem 1).

    Infinite horizon: (S, A, d), by the sparse linear solve (`method="solve"`) or score iteration
    (`method="iteration"`, Algorithm 1). Finite horizon: G[t, x, a, :], (T+1, S, A, d), or only the
    requested `times`. `dtype=np.float32` halves the memory of large problems.
    """
    policy = soft_policy(soft_q(mdp, reward, theta))
    jac = np.asarray(reward.jacobian(theta), dtype=dtype)
    return policy_q_gradient(mdp, jac, policy.astype(dtype), method=method, times=times)


def score_from_q_gradient(g: np.ndarray, policy: np.ndarray) -> np.ndarray:
    """Eq. 3: s(x, a) = g(x, a) - E_{a'~pi(.|x)}[g(x, a')]; works on (..., S, A, d)."""
    return g - np.einsum("...sa,...sad->...sd", policy, g)[..., None, :]


def bellman_score(
    mdp: TabularMDP,
    reward: Reward,
    theta: np.ndarray,
    method: str = "solve",
) -> np.ndarray:
    """The Bellman score grad_theta log pi^soft_theta (Definition 1, via Eq. 3).

    Returns s[x, a, :] (S, A, d), or s[t, x, a, :] (T+1, S, A, d) for a finite horizon.
    """
    policy = soft_policy(soft_q(mdp, reward, theta))
    jac = np.asarray(reward.jacobian(theta), dtype=np.float64)
    g = policy_q_gradient(mdp, jac, policy, method=method)
    return score_from_q_gradient(g, policy)
