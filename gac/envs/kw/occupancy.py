"""The occupancy (adjoint) route to exact likelihood gradients for Keane-Wolpin (Theorem 2, Eq. 8).

Every Q-gradient functional the estimators need is a signed sum of values
Gbar_k(s) = E_pi[sum_{j>=k} delta^(j-k) dr(s_j, a_j) | s_k = s] at a few (period, type, state)
points. By linearity such a sum
equals one contraction of the reward Jacobian with a forward measure m:
    sum_{k, s} c_k(s) Gbar_k(s) = sum_k sum_{tau, s, a} m_k(tau, s) pi_k(a|s) dr_k(s, a),
    m_0 = c_0,   m_{k+1} = c_{k+1} + delta * push_k(m_k),
    push_k(m)(s') = sum_{(s, a): child(s, a) = s'} m(s) pi_k(a|s)   (deterministic transitions).
One backward soft solve (the policy), one scalar forward pass and one contraction per period give
the whole 63-dim gradient: no (S, 63) Q-gradient arrays are ever formed.
- Eq. 7 = Eq. 8 (GAC's discounted log-likelihood): c_0 = the demos' empirical (type, initial state)
  distribution, c_k = 0 after, so m_k = delta^k d_k (the discounted state occupancy).
- The plain log-likelihood (exact MLE): sum_k log pi_k(a_k|s_k) has gradient (1/sigma) sum_k
  [dr(s_k, a_k) + delta Gbar_{k+1}(s_{k+1}) - Gbar_k(s_k)], since the demos' next state is
  child(s_k, a_k); so c_0 = -(empirical period-0 distribution) and c_k = (delta - 1) x (empirical
  period-k distribution) for k >= 1 (a signed measure), plus the undiscounted expert sum.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import torch

from gac.envs.kw.alloc import heap_allocations
from gac.envs.kw.fast_exp import exp_into
from gac.envs.kw.paths import PathRewards, discount_weights
from gac.envs.kw.reward import GradientSums
from gac.envs.kw.simulate import Demos
from gac.envs.kw.solve import KWModel

Sources = dict[int, np.ndarray]  # period k -> (n_types, S_k) source measure c_k


def occupancy_flows(
    model: KWModel,
    policy: list[np.ndarray],
    sources: Sources,
    log: bool = True,
    overwrite: bool = False,
) -> Iterator[tuple[int, np.ndarray]]:
    """Yield (k, flow_k) for k = 0..T-1 with flow_k(tau, a, s) = m_k(tau, s) pi_k(a|s), held
    action-major (n_types, A, S_k) float64 so every reduction runs over contiguous rows;
    m_0 = c_0 and m_{k+1} = c_{k+1} + delta push_k(m_k) (see the module doc). `policy`: log pi_k
    (`log`) or pi_k itself (`backward_pass(policy_as="probability")`: no exponentials here), each
    (n_types, S_k, A). With `overwrite` (a float64 policy its caller no longer needs) each flow
    is written over its period's policy instead of into new memory. Periods before the first
    source are skipped; only periods k and k + 1 are held."""
    if not sources:
        return
    _check_sources(model, sources)
    m = None
    for k in range(min(sources), model.horizon):
        m = _add_source(model, sources, k, m)
        pol_t = policy[k].transpose(0, 2, 1)  # action-major: contiguous from the backward pass
        in_place = overwrite and pol_t.dtype == np.float64 and pol_t.flags.c_contiguous
        flow = pol_t if in_place else np.empty(pol_t.shape)
        if log:
            if pol_t.dtype == np.float64 and pol_t.flags.c_contiguous:
                exp_into(pol_t, flow)  # pi_k(a|s); 0 where inadmissible
            else:
                np.exp(pol_t, out=flow)
            flow *= m[:, None, :]
        else:
            np.multiply(pol_t, m[:, None, :], out=flow)
        yield k, flow
        if k + 1 < model.horizon:
            m = model.delta * push_forward(model, k, flow)


def _check_sources(model: KWModel, sources: Sources) -> None:
    if sources and (min(sources) < 0 or max(sources) >= model.horizon):
        raise ValueError(
            f"source periods must lie in 0..{model.horizon - 1}, got {sorted(sources)}"
        )


def _add_source(model: KWModel, sources: Sources, k: int, m: np.ndarray | None) -> np.ndarray:
    """m_k: the measure pushed into period k (None before the first source) plus c_k."""
    src = sources.get(k)
    if src is None:
        return m
    src = np.asarray(src, dtype=np.float64)
    n = len(model.space.periods[k].states)
    if src.shape != (model.num_types, n):
        raise ValueError(
            f"source at period {k} must have shape ({model.num_types}, {n}), got {src.shape}"
        )
    return src if m is None else m + src


def push_forward(model: KWModel, period: int, flow: np.ndarray) -> np.ndarray:
    """Next-period state measure sum_{(s, a) -> s'} flow(tau, a, s), (n_types, S_{k+1}): one
    scatter-add over the cached action-major child indices for all types at once (torch's
    `index_add_` along the state axis: each child index is read once for the four types; 2.3x
    faster than one `np.bincount` per type, the same sums)."""
    child = model.action_major(period)[0].ravel()  # (A * S_k,); 0 where inadmissible (flow 0)
    n_next = len(model.space.periods[period + 1].states)
    flat = np.ascontiguousarray(flow, dtype=np.float64).reshape(flow.shape[0], -1)
    out = torch.zeros((flow.shape[0], n_next), dtype=torch.float64)
    out.index_add_(1, torch.from_numpy(child), torch.from_numpy(flat))
    return out.numpy()


def discounted_occupancy(
    model: KWModel, log_policy: list[np.ndarray], initial: np.ndarray
) -> list[np.ndarray]:
    """delta^k d_k(tau, s) from `initial` (n_types, S_0), list over k of (n_types, S_k); period k
    sums to delta^k * initial.sum()."""
    with heap_allocations():
        return [flow.sum(axis=1) for _, flow in occupancy_flows(model, log_policy, {0: initial})]


def state_occupancy(
    model: KWModel, log_policy: list[np.ndarray], initial: np.ndarray
) -> list[np.ndarray]:
    """Exact state marginals d_k(type, s) of a (possibly non-optimal) policy, list over k of
    (n_types, S_k); d_0 = initial, d_{k+1}(s') = sum_{s, a: child = s'} d_k(s) pi_k(a|s)
    (inadmissible actions carry no mass)."""
    out = [np.asarray(initial, dtype=np.float64)]
    with heap_allocations():
        for k in range(model.horizon - 1):
            flow = np.exp(log_policy[k].transpose(0, 2, 1).astype(np.float64, copy=False))
            np.copyto(flow, 0.0, where=model.action_major(k)[1][None])
            flow *= out[k][:, None, :]
            out.append(push_forward(model, k, flow))
    return out


def expected_reward_gradient(
    model: KWModel,
    theta: np.ndarray,
    period: int,
    weights: np.ndarray,
    wages: tuple[np.ndarray | None, ...] | None = None,
) -> np.ndarray:
    """sum_{tau, a, s} weights(tau, a, s) dr_tau(s, a) / dtheta at one period, (d,) float64;
    weights action-major (n_types, A, S_k) as `occupancy_flows` yields them
    (`KWReward.gradient_sum` on the period's design; `wages`: the period's type-free wages, as
    the solve kept them)."""
    return model.reward.gradient_sum(theta, model.design(period), weights, wages)


def learner_reward_gradient(
    model: KWModel,
    theta: np.ndarray,
    policy: list[np.ndarray],
    sources: Sources,
    log: bool = True,
    overwrite: bool = False,
    wages: list[tuple[np.ndarray | None, ...]] | None = None,
) -> np.ndarray:
    """sum_k sum c_k(s) Gbar_k(s) = sum_k E_{m_k, pi_k}[dr], (d,): the forward pass and the
    contraction, period by period (`policy`, `log` and `overwrite` as in `occupancy_flows`;
    `wages`: `Solution.wages` of the same theta, else recomputed)."""
    if not log and overwrite and sources:
        return _fused_learner_reward_gradient(model, theta, policy, sources, wages)
    out = np.zeros(model.num_params)
    with heap_allocations():
        for k, flow in occupancy_flows(model, policy, sources, log, overwrite):
            out += expected_reward_gradient(
                model, theta, k, flow, None if wages is None else wages[k]
            )
    return out


def _fused_learner_reward_gradient(
    model: KWModel,
    theta: np.ndarray,
    policy: list[np.ndarray],
    sources: Sources,
    wages: list[tuple[np.ndarray | None, ...]] | None,
) -> np.ndarray:
    """`learner_reward_gradient` from probabilities it may overwrite, in one pass per period:
    each block of states turns its policy into its flow (in place) and is contracted while in
    cache (`GradientSums`), then the whole period's flow is pushed forward. The same sums as
    `occupancy_flows` + `expected_reward_gradient`, without a separate pass for the flows."""
    _check_sources(model, sources)
    out = np.zeros(model.num_params)
    m = None
    with heap_allocations():
        for k in range(min(sources), model.horizon):
            m = _add_source(model, sources, k, m)
            flow = policy[k].transpose(0, 2, 1)  # (n_types, A, S_k), becomes m * pi in place
            if flow.dtype != np.float64 or not flow.flags.c_contiguous:
                flow = flow.astype(np.float64, order="C")
            design = model.design(k)
            sums = GradientSums(
                model.reward, theta, design, model.num_types, None if wages is None else wages[k]
            )
            for lo, hi, rows in design.blocks():
                block = flow[:, :, lo:hi]
                for tau in range(model.num_types):  # per type: 2x faster than one 3-d broadcast
                    np.multiply(block[tau], m[tau, lo:hi], out=block[tau])
                sums.add(block, rows, lo, hi)
            out += sums.total()
            if k + 1 < model.horizon:
                m = model.delta * push_forward(model, k, flow)
    return out


def empirical_distribution(model: KWModel, demos: Demos, period: int) -> np.ndarray:
    """Share of the demonstrated agents at each (type, state) of `period`, (n_types, S_k)."""
    out = np.zeros((model.num_types, len(model.space.periods[period].states)))
    np.add.at(out, (demos.type_id, demos.state[:, period]), 1.0 / demos.num_agents)
    return out


def likelihood_sources(model: KWModel, demos: Demos, discounted: bool) -> Sources:
    """Signed sources c_k of the learner term (see the module doc): discounted (Eq. 7/8):
    {0: -P0_hat}; plain likelihood: {0: -P0_hat, k: (delta - 1) d_hat_k}."""
    _check_horizon(model, demos)
    sources = {0: -empirical_distribution(model, demos, 0)}
    if not discounted:
        for k in range(1, model.horizon):
            sources[k] = (model.delta - 1.0) * empirical_distribution(model, demos, k)
    return sources


def _check_horizon(model: KWModel, demos: Demos) -> None:
    if demos.state.shape[1] != model.horizon:
        raise ValueError(
            f"demonstrations have {demos.state.shape[1]} periods, the model {model.horizon}"
        )


def log_likelihood_gradient(
    model: KWModel,
    theta: np.ndarray,
    policy: list[np.ndarray],
    demos: Demos,
    paths: PathRewards,
    discounted: bool,
    log: bool = True,
    overwrite: bool = False,
    wages: list[tuple[np.ndarray | None, ...]] | None = None,
) -> np.ndarray:
    """Exact gradient of the per-agent log-likelihood (1/N) sum_i sum_k w_k log pi_k(a_ik|s_ik),
    w_k = delta^k (`discounted`, Eq. 8) or 1 (plain likelihood), from the soft-optimal policy of
    theta (log pi_k, or pi_k with `log=False`) by the occupancy route, (d,); `overwrite`: the
    policy is scratch memory (see `occupancy_flows`); `wages`: the solve's (`keep_wages`)."""
    n, t = demos.state.shape
    w = discount_weights(t, model.delta) if discounted else np.ones(t)
    expert = paths.gradient(theta, np.tile(w, (n, 1)) / n)
    sources = likelihood_sources(model, demos, discounted)
    learner = learner_reward_gradient(model, theta, policy, sources, log, overwrite, wages)
    return (expert + learner) / model.sigma
