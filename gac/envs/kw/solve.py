"""Exact soft backward induction and the exact Q-gradient (score) pass for Keane-Wolpin.

Calendar period k = 0..T-1; t = T - k steps remaining. With deterministic transitions
    Q_k(s, a) = r(s, a) + delta * V_{k+1}(child(s, a)),   V_T = 0,
    V_k(s) = sigma * logsumexp_a(Q_k(s, a) / sigma),      pi_k = softmax(Q_k / sigma),
and Theorem 1's Q-gradient (finite horizon)
    G_k(s, a) = dr(s, a) + delta * Gbar_{k+1}(child(s, a)),  Gbar_k(s) = sum_a pi_k(a|s) G_k(s, a),
with the Bellman score (1 / sigma) (G_k(s, a) - Gbar_k(s)). Both recursions run backward over
periods and are fused: one pass holds only periods k and k+1 (never all of G), vectorised over the
states of a period, one latent type at a time.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from gac.envs.kw.alloc import heap_allocations
from gac.envs.kw.params import NUM_ACTIONS, KWParams
from gac.envs.kw.reward import Design, KWReward
from gac.envs.kw.states import KWStateSpace


class KWModel:
    """State space + reward + discount + logit scale; caches per-(period, type) designs."""

    def __init__(
        self,
        space: KWStateSpace,
        params: KWParams,
        sigma: float,
        dtype: type = np.float64,
        cache_designs: bool = True,
    ) -> None:
        if not sigma > 0:
            raise ValueError(f"sigma must be > 0, got {sigma}")
        self.space = space
        self.params = params
        self.reward = KWReward(params)
        self.delta = float(params.delta)
        self.sigma = float(sigma)
        self.dtype = dtype
        self.horizon = space.horizon
        self.num_types = space.num_types
        self.num_params = len(params.theta)
        self._cache: dict[int, Design] | None = {} if cache_designs else None
        self._action_major: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def design(self, period: int) -> Design:
        """Covariates of all states of `period`, shared by the types (cached when enabled)."""
        if self._cache is not None and period in self._cache:
            return self._cache[period]
        d = self.reward.design(self.space.periods[period].states, period, self.dtype)
        if self._cache is not None:
            self._cache[period] = d
        return d

    def action_major(self, period: int) -> tuple[np.ndarray, np.ndarray]:
        """(child_t, inadmissible_t) of `period`, each (A, S_k) contiguous (cached): child indices
        as np.intp (0 at the last period; what gathers and bincounts take without a cast) and the
        inadmissible mask, one row per action."""
        if period not in self._action_major:
            per = self.space.periods[period]
            child = per.child if period < self.horizon - 1 else np.zeros_like(per.child)
            self._action_major[period] = (
                np.ascontiguousarray(child.T, dtype=np.intp),
                np.ascontiguousarray(~per.admissible.T),
            )
        return self._action_major[period]

    def reward_values(self, theta: np.ndarray, period: int, type_id: int) -> np.ndarray:
        """r_theta(s, a) for all states of (period, type), (S_k, A)."""
        return self.reward.values(theta, self.design(period), type_id)


class ScoreQuery(NamedTuple):
    """State-actions at which to return Q-gradients: each (N,) int arrays."""

    period: np.ndarray
    type_id: np.ndarray
    state: np.ndarray
    action: np.ndarray


class Solution(NamedTuple):
    """Result of one backward pass.

    v0: (n_types, S_0) V_0 at the initial states. log_policy: list over periods k of
    (n_types, S_k, A) log pi_k (None unless kept). gbar0: (n_types, S_0, d) Gbar_0 = dV_0/dtheta
    (None unless a gradient pass). query_g, query_gbar: (N, d) G_k(s, a) and Gbar_k(s) at the query
    state-actions (None unless asked).
    """

    v0: np.ndarray
    log_policy: list[np.ndarray] | None
    gbar0: np.ndarray | None
    query_g: np.ndarray | None
    query_gbar: np.ndarray | None


def soft_backup(
    reward_t: np.ndarray,
    v_next: np.ndarray,
    child_t: np.ndarray,
    inadmissible_t: np.ndarray,
    delta: float,
    sigma: float,
    out: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Q = r + delta V_{k+1}(child) (finite-horizon soft Bellman backup) on action-major arrays
    (A, S): returns V (S,) and log pi (A, S), written into `out` when given. Every operation runs
    over contiguous rows (one gather, reductions across the A rows), which is several times
    faster than row-wise reductions on (S, A)."""
    dt = reward_t.dtype.type
    q = np.take(v_next, child_t, out=out)
    q *= dt(delta)
    q += reward_t
    np.copyto(q, dt(-np.inf), where=inadmissible_t)
    qmax = q.max(axis=0)
    q -= qmax
    q *= dt(1.0 / sigma)  # (Q - max) / sigma
    log_total = np.log(np.exp(q).sum(axis=0))
    v = qmax + dt(sigma) * log_total
    q -= log_total  # log pi = (Q - V) / sigma
    return v, q


def backward_pass(
    model: KWModel,
    theta: np.ndarray,
    keep_policy: bool = True,
    gradient: bool = False,
    query: ScoreQuery | None = None,
) -> Solution:
    """Soft backward induction over all states; with `gradient`, the fused Q-gradient pass.

    Returns V_0, optionally log pi_k for every period, Gbar_0 (n_types, S_0, d) and G / Gbar at
    `query` state-actions (which needs `gradient=True`). The solve keeps its temporaries on the
    heap (`gac.envs.kw.alloc.heap_allocations`); the Q-gradient pass does not (its (S_k, d) arrays
    would stay resident: +1.7 GB at T = 50).
    """
    if gradient:
        return _backward_pass(model, theta, keep_policy, gradient, query)
    with heap_allocations():
        return _backward_pass(model, theta, keep_policy, gradient, query)


def _backward_pass(
    model: KWModel,
    theta: np.ndarray,
    keep_policy: bool,
    gradient: bool,
    query: ScoreQuery | None,
) -> Solution:
    theta = np.asarray(theta, dtype=np.float64)
    if theta.shape != (model.num_params,):
        raise ValueError(f"theta must have shape ({model.num_params},), got {theta.shape}")
    if query is not None and not gradient:
        raise ValueError("score queries need gradient=True")
    space, dt, d = model.space, model.dtype, model.num_params
    periods = space.periods
    log_policy: list[np.ndarray | None] = [None] * model.horizon
    v_next = [np.zeros(1, dt) for _ in range(model.num_types)]
    g_next = [np.zeros((1, d), dt) for _ in range(model.num_types)]
    q_g = q_gbar = None
    if query is not None:
        q_g = np.zeros((len(query.period), d))
        q_gbar = np.zeros((len(query.period), d))
    for k in range(model.horizon - 1, -1, -1):
        per = periods[k]
        last = k == model.horizon - 1
        child = per.child if not last else np.zeros_like(per.child)
        indptr = np.arange(0, NUM_ACTIONS * len(per.states) + 1, NUM_ACTIONS)
        # log pi_k stored action-major (n_types, A, S_k), kept as its (n_types, S_k, A) view
        pol_t = (
            np.empty((model.num_types, NUM_ACTIONS, len(per.states)), dt) if keep_policy else None
        )
        child_t, inadmissible_t = model.action_major(k)
        design = model.design(k)
        base = model.reward.base_terms(theta, design)
        for tau in range(model.num_types):
            wages = model.reward.wages(theta, design, tau, base)
            r_t = model.reward.values_t(theta, design, tau, wages, base)
            v, log_pi_t = soft_backup(
                r_t, v_next[tau], child_t, inadmissible_t, model.delta, model.sigma,
                out=None if pol_t is None else pol_t[tau],
            )  # fmt: skip
            log_pi = log_pi_t.T
            if gradient:
                # Gbar_k(s) = sum_a pi (dr + delta Gbar_{k+1}(child)), held state-major (S, d).
                # The expectation over children is one sparse (S_k, S_{k+1}) product, faster
                # than five row gathers; the reward part is built parameter-major (contiguous).
                pi = np.exp(log_pi)
                if last:
                    gbar = np.ascontiguousarray(
                        model.reward.contract_t(theta, design, tau, pi, wages).T
                    )
                else:
                    flow = sp.csr_matrix(
                        ((dt(model.delta) * pi).ravel(), child.ravel(), indptr),
                        shape=(len(per.states), len(g_next[tau])),
                    )
                    gbar = flow @ g_next[tau]
                    gbar += model.reward.contract_t(theta, design, tau, pi, wages).T
                if query is not None:
                    rows = np.flatnonzero((query.period == k) & (query.type_id == tau))
                    if rows.size:
                        s, a = query.state[rows], query.action[rows]
                        onehot = np.eye(NUM_ACTIONS)[a]
                        sub = model.reward.design(per.states[s], k, dt)
                        q_g[rows] = model.reward.contract(theta, sub, tau, onehot)
                        if not last:
                            q_g[rows] += model.delta * g_next[tau][child[s, a]]
                        q_gbar[rows] = gbar[s]
                g_next[tau] = gbar
            v_next[tau] = v
        log_policy[k] = None if pol_t is None else pol_t.transpose(0, 2, 1)
    return Solution(
        v0=np.stack(v_next),
        log_policy=log_policy if keep_policy else None,
        gbar0=np.stack(g_next) if gradient else None,
        query_g=q_g,
        query_gbar=q_gbar,
    )


def solve(model: KWModel, theta: np.ndarray) -> Solution:
    """Soft-optimal policy for every period (log pi_k, (n_types, S_k, A)) and V_0."""
    return backward_pass(model, theta, keep_policy=True)


def directional_scores(
    model: KWModel, theta: np.ndarray, direction: np.ndarray, solution: Solution
) -> list[np.ndarray]:
    """Bellman score along one direction v, s_k(s, a) . v, for all states: list over k of
    (n_types, S_k, A). One scalar Q-gradient recursion (Theorem 1 contracted with v), used by the
    first-order counterfactual (Eq. 9)."""
    if solution.log_policy is None:
        raise ValueError("directional_scores needs a solution with log_policy")
    direction = np.asarray(direction, dtype=np.float64)
    out: list[np.ndarray] = [np.empty(0)] * model.horizon
    g_next = [np.zeros(1) for _ in range(model.num_types)]
    for k in range(model.horizon - 1, -1, -1):
        per = model.space.periods[k]
        last = k == model.horizon - 1
        child = per.child if not last else np.zeros_like(per.child)
        sk = np.empty((model.num_types, len(per.states), NUM_ACTIONS))
        for tau in range(model.num_types):
            pi = np.exp(solution.log_policy[k][tau].astype(np.float64))
            g = model.reward.directional(theta, model.design(k), tau, direction)
            g = g.astype(np.float64)
            g = g + model.delta * g_next[tau][child]
            g = np.where(per.admissible, g, 0.0)
            gbar = (pi * g).sum(axis=1)
            sk[tau] = np.where(per.admissible, (g - gbar[:, None]) / model.sigma, 0.0)
            g_next[tau] = gbar
        out[k] = sk
    return out


def make_model(
    table: str = "reestimated",
    horizon: int = 50,
    sigma: float = 2.5,
    exp_caps: int | tuple[int, int, int] | None = None,
    dtype: type = np.float64,
    cache_designs: bool = True,
) -> KWModel:
    """The KW97-extended model from a parameter table (see `gac.envs.kw.params.load_params`)."""
    from gac.envs.kw.params import load_params

    params = load_params(table)
    space = KWStateSpace(horizon, params.school_start, params.max_school, exp_caps)
    return KWModel(space, params, sigma, dtype=dtype, cache_designs=cache_designs)
