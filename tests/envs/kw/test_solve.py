"""Backward induction and the Q-gradient pass: stochastic rows, sigma -> 0, finite differences,
Theorem 2 (Eq. 7), and agreement with gac.tabular on a tiny horizon."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from gac.envs.kw.metrics import log_likelihood
from gac.envs.kw.params import NUM_ACTIONS
from gac.envs.kw.simulate import simulate
from gac.envs.kw.solve import KWModel, backward_pass, make_model, solve


def test_policies_are_stochastic_rows(model6):
    sol = solve(model6, model6.params.theta)
    for k, lp in enumerate(sol.log_policy):
        pi = np.exp(lp)
        np.testing.assert_allclose(pi.sum(-1), 1.0, atol=1e-12)
        adm = model6.space.periods[k].admissible
        assert np.all(pi[:, ~adm] == 0.0)


def _hard_argmax(model: KWModel, theta: np.ndarray) -> list[np.ndarray]:
    """Argmax policy of the sigma -> 0 limit (V = max_a Q)."""
    out = [None] * model.horizon
    v_next = [np.zeros(1)] * model.num_types
    for k in range(model.horizon - 1, -1, -1):
        per = model.space.periods[k]
        child = per.child if k < model.horizon - 1 else np.zeros_like(per.child)
        acts, vs = [], []
        for tau in range(model.num_types):
            q = model.reward_values(theta, k, tau) + model.delta * v_next[tau][child]
            q = np.where(per.admissible, q, -np.inf)
            acts.append(q.argmax(1))
            vs.append(q.max(1))
        out[k], v_next = np.stack(acts), vs
    return out


def test_small_sigma_approaches_the_argmax_policy():
    model = make_model(horizon=5, sigma=0.01)
    sol = solve(model, model.params.theta)
    hard = _hard_argmax(model, model.params.theta)
    for k in range(5):
        pi = np.exp(sol.log_policy[k])
        agree = (pi.argmax(-1) == hard[k]).mean()
        assert agree > 0.999
        assert np.median(pi.max(-1)) > 0.999


def test_q_gradient_scores_match_finite_differences(model4):
    theta = model4.params.theta
    demos = simulate(model4, solve(model4, theta), 40, np.random.default_rng(1))
    res = backward_pass(model4, theta, gradient=True, query=demos.query())
    grad = (res.query_g - res.query_gbar).sum(0) / (model4.sigma * demos.num_agents)
    eps = 1e-6
    for j in range(63):
        e = np.zeros(63)
        e[j] = eps
        fd = (
            log_likelihood(solve(model4, theta + e), demos)
            - log_likelihood(solve(model4, theta - e), demos)
        ) / (2 * eps)
        assert grad[j] == pytest.approx(fd, rel=1e-5, abs=1e-7), j


def test_gbar0_is_the_gradient_of_v0(model4, rng):
    theta = model4.params.theta
    res = backward_pass(model4, theta, gradient=True)
    v = rng.standard_normal(63)
    eps = 1e-6
    fd = (solve(model4, theta + eps * v).v0 - solve(model4, theta - eps * v).v0) / (2 * eps)
    np.testing.assert_allclose(res.gbar0 @ v, fd, rtol=1e-6, atol=1e-8)


def test_float32_solve_is_close_to_float64():
    m64, m32 = make_model(horizon=6), make_model(horizon=6, dtype=np.float32)
    a, b = solve(m64, m64.params.theta), solve(m32, m32.params.theta)
    np.testing.assert_allclose(b.v0, a.v0, rtol=1e-5)
    for lp64, lp32 in zip(a.log_policy, b.log_policy, strict=True):
        np.testing.assert_allclose(np.exp(lp32), np.exp(lp64), atol=1e-4)


class _FlatReward:
    """The KW reward on the flattened (period, type, state) space, scaled by 1/sigma."""

    def __init__(self, model: KWModel, offsets: list[int], num_states: int) -> None:
        self.model, self.offsets, self.num_states, self.dim = model, offsets, num_states, 63

    def _rows(self, theta, fn):
        out = np.zeros((self.num_states, NUM_ACTIONS) + fn.shape_tail)
        for k in range(self.model.horizon):
            n = len(self.model.space.periods[k].states)
            for tau in range(4):
                start = self.offsets[k] + tau * n
                out[start : start + n] = fn(theta, k, tau)
        return out / self.model.sigma

    def values(self, theta):
        fn = lambda th, k, tau: self.model.reward_values(th, k, tau)  # noqa: E731
        fn.shape_tail = ()
        return self._rows(theta, fn)

    def jacobian(self, theta):
        fn = lambda th, k, tau: self.model.reward.jacobian(th, self.model.design(k), tau)  # noqa: E731
        fn.shape_tail = (63,)
        return self._rows(theta, fn)


def test_agrees_with_gac_tabular_on_a_tiny_horizon():
    from gac.tabular import TabularMDP, log_soft_policy, q_gradient, soft_q

    model = make_model(horizon=3)
    sizes = [4 * len(p.states) for p in model.space.periods]
    offsets = list(np.cumsum([0] + sizes))
    n = offsets[-1] + 1  # + one absorbing terminal state
    rows, cols = [], []
    for k, per in enumerate(model.space.periods):
        m = len(per.states)
        for tau in range(4):
            for a in range(NUM_ACTIONS):
                src = offsets[k] + tau * m + np.arange(m)
                dst = (
                    np.full(m, n - 1)
                    if k == model.horizon - 1
                    else offsets[k + 1]
                    + tau * len(model.space.periods[k + 1].states)
                    + per.child[:, a]
                )
                rows.append(src * NUM_ACTIONS + a)
                cols.append(dst)
    rows.append((n - 1) * NUM_ACTIONS + np.arange(NUM_ACTIONS))
    cols.append(np.full(NUM_ACTIONS, n - 1))
    r, c = np.concatenate(rows), np.concatenate(cols)
    trans = sp.csr_matrix((np.ones(len(r)), (r, c)), shape=(n * NUM_ACTIONS, n))
    initial = np.zeros(n)
    initial[: sizes[0]] = 1.0 / sizes[0]
    mdp = TabularMDP(trans, initial, model.delta, horizon=model.horizon - 1)
    reward = _FlatReward(model, offsets, n)
    theta = model.params.theta
    t0 = model.horizon - 1  # steps remaining at period 0
    logpi_tab = log_soft_policy(soft_q(mdp, reward, theta))[t0][: sizes[0]]
    g_tab = q_gradient(mdp, reward, theta, times=[t0])[0][: sizes[0]]
    sol = solve(model, theta)
    np.testing.assert_allclose(logpi_tab.reshape(4, -1, NUM_ACTIONS), sol.log_policy[0], atol=1e-9)
    m0 = len(model.space.periods[0].states)
    idx = np.arange(m0)
    from gac.envs.kw.solve import ScoreQuery

    for a in range(NUM_ACTIONS):
        q = ScoreQuery(
            np.zeros(4 * m0, int), np.repeat(np.arange(4), m0), np.tile(idx, 4), np.full(4 * m0, a)
        )
        res = backward_pass(model, theta, gradient=True, query=q)
        np.testing.assert_allclose(res.query_g / model.sigma, g_tab[:, a], rtol=1e-8, atol=1e-10)
