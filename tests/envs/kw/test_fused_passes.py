"""The occupancy route's fused pieces each equal the plain computation they replace: the solve that
keeps pi itself (and the exact log pi at the demos), the wages it keeps, the blockwise design
products, the scatter-add push, the faster exponential."""

from __future__ import annotations

import numpy as np
import pytest

import gac.envs.kw.reward as kw_reward
from gac.algos.kw.estimators import KWProblem, gac_exact_objective, mle_objective
from gac.envs.kw.fast_exp import exp_backend, exp_into
from gac.envs.kw.metrics import log_likelihood
from gac.envs.kw.occupancy import (
    learner_reward_gradient,
    likelihood_sources,
    occupancy_flows,
    push_forward,
)
from gac.envs.kw.params import parameter_scale
from gac.envs.kw.paths import PathRewards
from gac.envs.kw.simulate import initial_distribution, simulate
from gac.envs.kw.solve import backward_pass, make_model, solve


@pytest.fixture(scope="module")
def problem() -> KWProblem:
    model = make_model(horizon=6, exp_caps=3)
    theta = model.params.theta + 0.5 * parameter_scale(model.params.names)
    demos = simulate(model, solve(model, theta), 60, np.random.default_rng(0))
    return KWProblem(
        model, demos, PathRewards(model, demos), theta, parameter_scale(model.params.names)
    )


def test_the_probability_solve_is_the_exponential_of_the_log_solve(problem):
    model, theta, demos = problem.model, problem.theta_init, problem.demos
    logs = backward_pass(model, theta)
    probs = backward_pass(model, theta, policy_as="probability", query=demos.query())
    assert probs.log_policy is None and logs.policy is None
    np.testing.assert_allclose(probs.v0, logs.v0, rtol=1e-14)
    for lp, p in zip(logs.log_policy, probs.policy, strict=True):
        np.testing.assert_allclose(p, np.exp(lp), rtol=1e-13, atol=1e-300)
    # the exact log pi at the demos gives the same likelihood as the stored log policy
    at = np.stack([logs.log_policy[k][demos.type_id, demos.state[:, k], demos.action[:, k]]
                   for k in range(model.horizon)], axis=1)  # fmt: skip
    # (Q - V) / sigma from Q, V ~ 1e2: a few 1e-15 absolute either way
    np.testing.assert_allclose(probs.query_log_policy.reshape(at.shape), at, rtol=1e-12, atol=1e-13)
    for discount in (1.0, model.delta):
        assert log_likelihood(probs, demos, discount) == pytest.approx(
            log_likelihood(logs, demos, discount), rel=1e-13
        )
    with pytest.raises(ValueError, match="policy_as"):
        backward_pass(model, theta, policy_as="odds")


def test_an_inadmissible_queried_action_has_log_probability_minus_infinity(problem):
    model, theta = problem.model, problem.theta_init
    k = next(k for k, per in enumerate(model.space.periods) if (~per.admissible).any())
    s, a = np.argwhere(~model.space.periods[k].admissible)[0]
    query = problem.demos.query()._replace(
        period=np.array([k]), type_id=np.array([1]), state=np.array([s]), action=np.array([a])
    )
    assert backward_pass(model, theta, query=query).query_log_policy[0] == -np.inf


def test_a_likelihood_needs_the_log_policy_or_the_demos_queried(problem):
    sol = backward_pass(problem.model, problem.theta_init, policy_as="probability")
    with pytest.raises(ValueError, match="queried at the demos"):
        log_likelihood(sol, problem.demos)


def test_kept_wages_are_those_the_contraction_recomputes(problem):
    model, theta = problem.model, problem.theta_init
    sol = backward_pass(model, theta, policy_as="probability", keep_wages=True)
    k = 4
    weights = np.random.default_rng(1).random(
        (model.num_types, 5, len(model.space.periods[k].states))
    )
    design = model.design(k)
    kept = model.reward.gradient_sum(theta, design, weights, sol.wages[k])
    fresh = model.reward.gradient_sum(theta, design, weights)
    np.testing.assert_allclose(kept, fresh, rtol=1e-14, atol=1e-14)
    assert backward_pass(model, theta).wages is None


@pytest.mark.parametrize("make", [gac_exact_objective, mle_objective], ids=["gac", "mle"])
def test_blockwise_design_products_give_the_one_block_gradient(problem, make, monkeypatch):
    theta = problem.theta_init
    whole = make(problem, form="occupancy")(theta)
    reference = make(problem, form="q_gradient")(theta)
    monkeypatch.setattr(kw_reward, "DESIGN_CHUNK", 7)  # many blocks per period, a ragged last one
    assert len(list(problem.model.design(5).blocks())) > 3
    blocked = make(problem, form="occupancy")(theta)
    blocked_ref = make(problem, form="q_gradient")(theta)
    scale = np.abs(whole.grad).max()
    assert np.abs(blocked.grad - whole.grad).max() / scale < 1e-13
    assert np.abs(blocked_ref.grad - reference.grad).max() / scale < 1e-13
    assert np.abs(blocked.grad - reference.grad).max() / scale < 1e-8
    assert blocked.value == pytest.approx(whole.value, rel=1e-14)


def test_flows_from_probabilities_in_place_equal_flows_from_logs(problem):
    model, theta = problem.model, problem.theta_init
    init = initial_distribution(model)
    logs = [f.copy() for _, f in occupancy_flows(model, solve(model, theta).log_policy, {0: init})]
    probs = backward_pass(model, theta, policy_as="probability")
    flows = [
        f for _, f in occupancy_flows(model, probs.policy, {0: init}, log=False, overwrite=True)
    ]
    for k, (a, b) in enumerate(zip(logs, flows, strict=True)):
        np.testing.assert_allclose(b, a, rtol=1e-13, atol=1e-300)
        assert np.shares_memory(b, probs.policy[k])  # written over the policy, no new memory


def test_the_push_is_a_bincount_per_type(problem):
    model = problem.model
    k = 3
    child = model.action_major(k)[0].ravel()
    n_next = len(model.space.periods[k + 1].states)
    flow = np.random.default_rng(2).random((model.num_types, 5, len(model.space.periods[k].states)))
    ref = np.stack([np.bincount(child, weights=f.ravel(), minlength=n_next) for f in flow])
    np.testing.assert_allclose(push_forward(model, k, flow), ref, rtol=1e-15)


def test_the_fast_exponential_is_the_exponential():
    assert exp_backend() in ("numpy", "torch")
    x = np.linspace(-745.0, 20.0, 10_001)
    x[::7] = -np.inf
    ref = np.exp(x)
    out = np.empty_like(x)
    assert exp_into(x, out) is out
    np.testing.assert_allclose(out, ref, rtol=4e-16, atol=0)
    y = x.astype(np.float32)
    exp_into(y)  # in place
    np.testing.assert_allclose(y, np.exp(x.astype(np.float32)), rtol=3e-7)
    strided = x[::2]
    np.testing.assert_array_equal(exp_into(strided, np.empty_like(strided)), np.exp(strided))
    with pytest.raises(ValueError, match="exp_into"):
        exp_into(x, np.empty(3))


@pytest.mark.parametrize("discounted", [True, False])
def test_the_fused_forward_pass_equals_flows_then_contraction(problem, discounted):
    model, theta = problem.model, problem.theta_init
    sources = likelihood_sources(model, problem.demos, discounted)
    generic = learner_reward_gradient(model, theta, solve(model, theta).log_policy, sources)
    probs = backward_pass(model, theta, policy_as="probability", keep_wages=True)
    fused = learner_reward_gradient(
        model, theta, probs.policy, sources, log=False, overwrite=True, wages=probs.wages
    )
    np.testing.assert_allclose(fused, generic, rtol=1e-12, atol=1e-13 * np.abs(generic).max())
