"""Ground truth: on a 6-state, 3-action random MDP (gamma = 0.8, one-hot inputs, a 34-parameter
reward MLP) the learned g_psi converges to the exact Q-gradient G = (I - gamma P_pi)^{-1} grad r.

Bounds (relative Frobenius error ||g - G||_F / ||G||_F over all 18 state-actions, after 2000
Algorithm 2 iterations of batch 256): 0.05 with exact expectations over a' (offline: the
buffer's own a'; online: E_{a'~pi}), 0.15 with sampled a' ~ pi. For scale, the Q-gradients of
the behaviour and soft-optimal policies differ by 0.26, and the Eq. 3 score is 14% of |G|.
Measured on this machine: about 0.02-0.03 for all of them (docs/score.md has the curves).
"""

import copy

import numpy as np
import pytest
import torch

from gac.score import ScoreLearner, num_params, score_learning
from gac.tabular import ModuleReward, TabularMDP, policy_q_gradient, q_gradient
from tests.score.tabular_problem import (
    all_pairs,
    collect,
    exact_q_gradient,
    expected_policy,
    learned_table,
    make_problem,
    make_sampler,
    relative_error,
    sampled_policy,
    soft_backup,
    softmax,
)

NUM_STEPS = 2000
BOUND_EXPECTED, BOUND_SAMPLED, BOUND_SCORE = 0.05, 0.15, 0.2


@pytest.fixture(scope="module")
def problem():
    return make_problem(seed=0)


@pytest.fixture(scope="module")
def buffer(problem):
    return collect(problem, 50_000, seed=1)


def make_learner(problem, use_score_net: bool = False) -> ScoreLearner:
    return ScoreLearner(
        problem.num_states,
        problem.num_actions,
        num_params(problem.reward),
        problem.gamma,
        hidden_dim=128,
        hidden_depth=2,
        use_score_net=use_score_net,
        lr_q_gradient=1e-3,
        lr_score=1e-3,
        alpha_g=0.05,
        seed=0,
    )


def test_reference_agrees_with_gac_tabular(problem) -> None:
    """The dense-solve reference equals gac.tabular's policy_q_gradient and q_gradient."""
    S, A = problem.num_states, problem.num_actions
    mdp = TabularMDP(problem.transitions, np.full(S, 1.0 / S), problem.gamma)
    obs, action = all_pairs(S, A)
    # ModuleReward casts its module to float64 in place: give it a copy
    reward = ModuleReward(copy.deepcopy(problem.reward.net), torch.cat([obs, action], 1), S, A)
    theta = reward.initial_theta()
    np.testing.assert_allclose(reward.jacobian(theta), problem.jacobian, atol=1e-6)
    behaviour = policy_q_gradient(mdp, problem.jacobian, problem.behaviour)
    assert relative_error(exact_q_gradient(problem, problem.behaviour), behaviour) < 1e-10
    soft = q_gradient(mdp, reward, theta)
    assert relative_error(exact_q_gradient(problem, problem.soft_optimal), soft) < 1e-6


def test_offline_converges_to_behaviour_q_gradient(problem, buffer) -> None:
    """policy=None: a' from the buffer, so g_psi -> Q-gradient of the behaviour policy."""
    learner = make_learner(problem)
    score_learning(problem.reward, learner, make_sampler(problem, buffer, 256, 2), NUM_STEPS)
    g = learned_table(learner, problem.num_states, problem.num_actions)
    assert relative_error(g, exact_q_gradient(problem, problem.behaviour)) < BOUND_EXPECTED
    assert relative_error(g, exact_q_gradient(problem, problem.soft_optimal)) > 0.15


def test_online_expected_converges_to_soft_optimal_q_gradient_and_score(problem, buffer) -> None:
    """a' ~ pi* taken in exact expectation; the score net regresses Eq. 5 with E_{a'~pi*}."""
    learner = make_learner(problem, use_score_net=True)
    pi = problem.soft_optimal
    sampler = make_sampler(problem, buffer, 256, 2)
    score_learning(problem.reward, learner, sampler, NUM_STEPS, policy=expected_policy(pi))
    S, A = problem.num_states, problem.num_actions
    exact = exact_q_gradient(problem, pi)
    assert relative_error(learned_table(learner, S, A), exact) < BOUND_EXPECTED
    exact_score = exact - np.einsum("sa,sad->sd", pi, exact)[:, None, :]  # Eq. 3
    s = learner.score(*all_pairs(S, A)).double().numpy().reshape(S, A, -1)
    assert relative_error(s, exact_score) < BOUND_SCORE


def test_online_sampled_next_actions(problem, buffer) -> None:
    """a' ~ pi* sampled (one sample per transition): looser bound for the extra noise."""
    learner = make_learner(problem)
    policy = sampled_policy(problem.soft_optimal, seed=3)
    sampler = make_sampler(problem, buffer, 256, 2)
    score_learning(problem.reward, learner, sampler, NUM_STEPS, policy=policy)
    g = learned_table(learner, problem.num_states, problem.num_actions)
    assert relative_error(g, exact_q_gradient(problem, problem.soft_optimal)) < BOUND_SAMPLED


def test_with_rl_step_tracks_the_improving_policy(problem, buffer) -> None:
    """Algorithm 2 with an RL step: one soft Bellman backup (Eq. 2) of a tabular Q per
    iteration, pi = softmax(Q) from uniform; g_psi follows pi to the soft-optimal Q-gradient."""
    S, A = problem.num_states, problem.num_actions
    with torch.no_grad():
        r = problem.reward(*all_pairs(S, A)).double().numpy().reshape(S, A)
    q = np.zeros((S, A))
    pi = softmax(q)

    def rl_step() -> dict[str, float]:
        q[:] = soft_backup(problem.transitions, r, problem.gamma, q)
        pi[:] = softmax(q)
        return {"train/policy_gap": float(np.abs(pi - problem.soft_optimal).max())}

    learner = make_learner(problem)
    sampler = make_sampler(problem, buffer, 256, 2)
    metrics = score_learning(
        problem.reward, learner, sampler, NUM_STEPS, policy=expected_policy(pi), rl_step=rl_step
    )
    assert metrics["train/policy_gap"] < 1e-8
    g = learned_table(learner, S, A)
    assert relative_error(g, exact_q_gradient(problem, problem.soft_optimal)) < BOUND_EXPECTED
