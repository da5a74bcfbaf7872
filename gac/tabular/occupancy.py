"""Discounted occupancy measures (Eq. 1): conditional rho_pi(.|x, a) and unconditional rho_pi(x, a).

Finite horizon: the policy is non-stationary, policy[t] used with t steps remaining; the trajectory
starts with T steps remaining, x_0 ~ P_0, a_0 ~ pi_T(.|x_0).
"""

from __future__ import annotations

import numpy as np

from gac.tabular.linalg import solve_discounted
from gac.tabular.mdp import TabularMDP, check_policy

MAX_CONDITIONAL_STATE_ACTIONS = 4000


def state_marginals(
    mdp: TabularMDP,
    policy: np.ndarray,
    num_steps: int | None = None,
    initial: np.ndarray | None = None,
) -> np.ndarray:
    """Undiscounted state-action marginals d_k(x, a) = Pr(x_k = x, a_k = a), k = 0..K-1.

    Finite horizon: K = T + 1 and a_k ~ policy[T - k]; infinite horizon: K = `num_steps`.
    Returns (K, S, A).
    """
    p0 = mdp.initial if initial is None else np.asarray(initial, dtype=np.float64)
    if mdp.finite:
        num_steps = mdp.horizon + 1
        step_policy = [policy[mdp.horizon - k] for k in range(num_steps)]
    else:
        if num_steps is None:
            raise ValueError("infinite-horizon marginals need num_steps")
        check_policy(policy, mdp.num_states, mdp.num_actions)
        step_policy = [policy] * num_steps
    PT = mdp.P.T.tocsr()
    out = np.empty((num_steps, mdp.num_states, mdp.num_actions))
    state = p0
    for k in range(num_steps):
        out[k] = state[:, None] * step_policy[k]
        state = PT @ out[k].reshape(-1)
    return out


def occupancy(mdp: TabularMDP, policy: np.ndarray, initial: np.ndarray | None = None) -> np.ndarray:
    """Unconditional discounted occupancy rho_pi(x, a) = sum_n gamma^n Pr(x_n = x, a_n = a), (S, A).

    Infinite horizon: solves (I - gamma M_pi^T) mu = P_0 for the state occupancy mu, then
    rho(x, a) = mu(x) pi(a|x). Finite horizon: the sum over n = 0..T of the marginals.
    """
    p0 = mdp.initial if initial is None else np.asarray(initial, dtype=np.float64)
    if mdp.finite:
        marginals = state_marginals(mdp, policy, initial=p0)
        discounts = mdp.gamma ** np.arange(mdp.horizon + 1)
        return np.einsum("k,ksa->sa", discounts, marginals)
    check_policy(policy, mdp.num_states, mdp.num_actions)
    mu = solve_discounted(mdp.state_transition(policy).T.tocsr(), p0, mdp.gamma)
    return mu[:, None] * policy


def conditional_occupancy(mdp: TabularMDP, policy: np.ndarray, t: int | None = None) -> np.ndarray:
    """Conditional discounted occupancy rho_{pi,t}(x', a' | x, a) of Eq. 1, shape (S, A, S, A).

    Infinite horizon: (I - gamma P_pi)^{-1}. Finite horizon: t steps remaining (default T),
    rho_t = I + gamma P_{pi_{t-1}} rho_{t-1}. Dense: only for small MDPs.
    """
    S, A = mdp.num_states, mdp.num_actions
    n = S * A
    if n > MAX_CONDITIONAL_STATE_ACTIONS:
        raise ValueError(
            f"conditional occupancy is dense (S*A)^2; S*A={n} exceeds {MAX_CONDITIONAL_STATE_ACTIONS}"
        )
    P = mdp.P.toarray()  # (S*A, S)
    if not mdp.finite:
        check_policy(policy, S, A)
        P_pi = (P[:, :, None] * policy[None, :, :]).reshape(n, n)
        rho = np.linalg.solve(np.eye(n) - mdp.gamma * P_pi, np.eye(n))
        return rho.reshape(S, A, S, A)
    t = mdp.horizon if t is None else int(t)
    rho = np.eye(n)
    for k in range(1, t + 1):
        P_pi = (P[:, :, None] * policy[k - 1][None, :, :]).reshape(n, n)
        rho = np.eye(n) + mdp.gamma * P_pi @ rho
    return rho.reshape(S, A, S, A)


def expected_features(mdp: TabularMDP, rho: np.ndarray, features: np.ndarray) -> np.ndarray:
    """E_{x,a ~ rho}[phi(x, a)] = sum rho(x, a) phi(x, a, :) for phi (S, A, d)."""
    return np.einsum("sa,sad->d", rho, features)


__all__ = ["state_marginals", "occupancy", "conditional_occupancy", "expected_features"]
