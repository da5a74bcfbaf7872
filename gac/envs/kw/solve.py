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
from gac.envs.kw.fast_exp import exp_into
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
    (n_types, S_k, A) log pi_k (None unless kept as logs). gbar0: (n_types, S_0, d) Gbar_0 =
    dV_0/dtheta (None unless a gradient pass). query_g, query_gbar: (N, d) G_k(s, a) and Gbar_k(s)
    at the query state-actions (None unless asked). policy: list over k of (n_types, S_k, A) pi_k
    itself (None unless kept as probabilities, `policy_as="probability"`). query_log_policy: (N,)
    log pi_k(a|s) at the query state-actions, exact (None unless a query was given). wages: list
    over k of the type-free wages per action (`BaseTerms.wage`; None unless kept), what the
    occupancy route's contraction would otherwise recompute.
    """

    v0: np.ndarray
    log_policy: list[np.ndarray] | None
    gbar0: np.ndarray | None
    query_g: np.ndarray | None
    query_gbar: np.ndarray | None
    policy: list[np.ndarray] | None = None
    query_log_policy: np.ndarray | None = None
    wages: list[tuple[np.ndarray | None, ...]] | None = None


def soft_backup(
    reward_t: np.ndarray,
    v_next: np.ndarray,
    child_t: np.ndarray,
    inadmissible_t: np.ndarray,
    delta: float,
    sigma: float,
    out: np.ndarray | None = None,
    probabilities: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Q = r + delta V_{k+1}(child) (finite-horizon soft Bellman backup) on action-major arrays
    (A, S): returns V (S,) and log pi (A, S), or pi itself with `probabilities` (then without a
    temporary: the exponentials become the policy in place), written into `out` when given.
    Every operation runs over contiguous rows (one gather, reductions across the A rows), which
    is several times faster than row-wise reductions on (S, A)."""
    dt = reward_t.dtype.type
    q = np.take(v_next, child_t, out=out)
    q *= dt(delta)
    q += reward_t
    np.copyto(q, dt(-np.inf), where=inadmissible_t)
    qmax = q.max(axis=0)
    q -= qmax
    q *= dt(1.0 / sigma)  # (Q - max) / sigma
    if probabilities:
        total = exp_into(q).sum(axis=0)
        q *= 1.0 / total  # pi = exp((Q - max) / sigma) / sum_a (one division per state)
        log_total = np.log(total)
    else:
        log_total = np.log(exp_into(q, np.empty_like(q)).sum(axis=0))
        q -= log_total  # log pi = (Q - V) / sigma
    v = qmax + dt(sigma) * log_total
    return v, q


POLICY_FORMS = ("log", "probability")


def backward_pass(
    model: KWModel,
    theta: np.ndarray,
    keep_policy: bool = True,
    gradient: bool = False,
    query: ScoreQuery | None = None,
    policy_as: str = "log",
    keep_wages: bool = False,
) -> Solution:
    """Soft backward induction over all states; with `gradient`, the fused Q-gradient pass.

    Returns V_0, optionally the policy of every period (log pi_k, or pi_k itself with
    `policy_as="probability"`: what the occupancy route multiplies by, without an exponential
    per state-action), Gbar_0 (n_types, S_0, d), the exact log pi at `query` state-actions and,
    with `gradient`, G / Gbar there; `keep_wages` keeps each period's type-free wages
    (3 floats per state). The solve keeps its temporaries on the heap
    (`gac.envs.kw.alloc.heap_allocations`); the Q-gradient pass does not (its (S_k, d) arrays
    would stay resident: +1.7 GB at T = 50).
    """
    if policy_as not in POLICY_FORMS:
        raise ValueError(f"policy_as must be one of {POLICY_FORMS}, got {policy_as!r}")
    args = (model, theta, keep_policy, gradient, query, policy_as == "probability", keep_wages)
    if gradient:
        return _backward_pass(*args)
    with heap_allocations():
        return _backward_pass(*args)


def _query_rows(query: ScoreQuery | None, period: int, type_id: int) -> np.ndarray:
    if query is None:
        return np.zeros(0, dtype=np.intp)
    return np.flatnonzero((query.period == period) & (query.type_id == type_id))


def _backward_pass(
    model: KWModel,
    theta: np.ndarray,
    keep_policy: bool,
    gradient: bool,
    query: ScoreQuery | None,
    probabilities: bool,
    keep_wages: bool,
) -> Solution:
    theta = np.asarray(theta, dtype=np.float64)
    if theta.shape != (model.num_params,):
        raise ValueError(f"theta must have shape ({model.num_params},), got {theta.shape}")
    space, dt, d = model.space, model.dtype, model.num_params
    periods = space.periods
    policy: list[np.ndarray | None] = [None] * model.horizon
    wages_kept: list[tuple[np.ndarray | None, ...] | None] = [None] * model.horizon
    # one store for every period's wages, taken before the pass's temporaries: arrays kept per
    # period between them would keep the heap from reusing its freed temporaries (measured: a
    # solve 15% slower at T = 50)
    work = model.reward.work_actions
    sizes = [len(per.states) for per in periods]
    wage_store = np.empty((len(work), sum(sizes) if keep_wages else 0), dt)
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    v_next = [np.zeros(1, dt) for _ in range(model.num_types)]
    g_next = [np.zeros((1, d), dt) for _ in range(model.num_types)]
    q_g = q_gbar = q_log_pi = None
    if query is not None:
        q_log_pi = np.zeros(len(query.period))
        if gradient:
            q_g = np.zeros((len(query.period), d))
            q_gbar = np.zeros((len(query.period), d))
    for k in range(model.horizon - 1, -1, -1):
        per = periods[k]
        last = k == model.horizon - 1
        child = per.child if not last else np.zeros_like(per.child)
        indptr = np.arange(0, NUM_ACTIONS * len(per.states) + 1, NUM_ACTIONS)
        # the policy stored action-major (n_types, A, S_k), kept as its (n_types, S_k, A) view
        pol_t = (
            np.empty((model.num_types, NUM_ACTIONS, len(per.states)), dt) if keep_policy else None
        )
        child_t, inadmissible_t = model.action_major(k)
        design = model.design(k)
        base = model.reward.base_terms(theta, design)
        if keep_wages:
            kept: list[np.ndarray | None] = [None] * NUM_ACTIONS
            for row, a in enumerate(work):
                kept[a] = wage_store[row, offsets[k] : offsets[k + 1]]
                kept[a][:] = base.wage[a]
            wages_kept[k] = tuple(kept)
        for tau in range(model.num_types):
            wages = model.reward.wages(theta, design, tau, base)
            r_t = model.reward.values_t(theta, design, tau, wages, base)
            v, pol_tau = soft_backup(
                r_t, v_next[tau], child_t, inadmissible_t, model.delta, model.sigma,
                out=None if pol_t is None else pol_t[tau], probabilities=probabilities,
            )  # fmt: skip
            rows = _query_rows(query, k, tau)
            if rows.size:
                s_q, a_q = query.state[rows], query.action[rows]
                # log pi = (r + delta V_{k+1}(child) - V) / sigma, exact in either policy form
                q_sa = r_t[a_q, s_q] + model.delta * v_next[tau][child_t[a_q, s_q]]
                q_log_pi[rows] = (q_sa - v[s_q]) / model.sigma
                q_log_pi[rows[inadmissible_t[a_q, s_q]]] = -np.inf
            if gradient:
                # Gbar_k(s) = sum_a pi (dr + delta Gbar_{k+1}(child)), held state-major (S, d).
                # The expectation over children is one sparse (S_k, S_{k+1}) product, faster
                # than five row gathers; the reward part is built parameter-major (contiguous).
                pi = pol_tau.T if probabilities else np.exp(pol_tau.T)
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
                if rows.size:
                    onehot = np.eye(NUM_ACTIONS)[a_q]
                    sub = model.reward.design(per.states[s_q], k, dt)
                    q_g[rows] = model.reward.contract(theta, sub, tau, onehot)
                    if not last:
                        q_g[rows] += model.delta * g_next[tau][child[s_q, a_q]]
                    q_gbar[rows] = gbar[s_q]
                g_next[tau] = gbar
            v_next[tau] = v
        policy[k] = None if pol_t is None else pol_t.transpose(0, 2, 1)
    kept = policy if keep_policy else None
    return Solution(
        v0=np.stack(v_next),
        log_policy=None if probabilities else kept,
        gbar0=np.stack(g_next) if gradient else None,
        query_g=q_g,
        query_gbar=q_gbar,
        policy=kept if probabilities else None,
        query_log_policy=q_log_pi,
        wages=wages_kept if keep_wages else None,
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
