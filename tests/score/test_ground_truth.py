"""Ground truth: on a 6-state, 3-action random MDP (gamma = 0.8, one-hot inputs, a 34-parameter
reward MLP) the learned g_psi converges to the exact Q-gradient G = (I - gamma P_pi)^{-1} grad r.

Bounds (relative Frobenius error ||g - G||_F / ||G||_F over all 18 state-actions, after 1500
Algorithm 2 iterations of batch 256): 0.05 with exact expectations over a' (offline: the
buffer's own a'; online: E_{a'~pi}), 0.15 with sampled a' ~ pi; 0.2 for the score network
(Eq. 5), whose target is a difference 7x smaller than G. For scale, the Q-gradients of the
behaviour and soft-optimal policies differ by 0.26. Measured: 0.02-0.03 for g_psi, ~0.1 for
s_omega (docs/score.md has the curves, from tests/score/ground_truth_curve.py).
"""

import copy

import numpy as np
import pytest
import torch

from gac.score import score_learning
from gac.tabular import ModuleReward, TabularMDP, policy_q_gradient, q_gradient
from tests.score.tabular_problem import (
    all_pairs,
    collect,
    exact_q_gradient,
    learned_table,
    make_problem,
    make_run,
    make_tracking_run,
    relative_error,
)

NUM_STEPS = 1500
TRACKING_STEPS, BOUND_TRACKING = 3200, 0.08
BOUND_EXPECTED, BOUND_SAMPLED, BOUND_SCORE = 0.05, 0.15, 0.2


@pytest.fixture(scope="module")
def problem():
    return make_problem(seed=0)


@pytest.fixture(scope="module")
def buffer(problem):
    return collect(problem, 50_000, seed=1)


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


def run_mode(problem, buffer, mode: str, use_score_net: bool = False, precision: str = "float32"):
    run = make_run(problem, buffer, mode, seed=0, use_score_net=use_score_net, precision=precision)
    metrics = score_learning(
        problem.reward, run.learner, run.sampler, NUM_STEPS, policy=run.policy, rl_step=run.rl_step
    )
    g = learned_table(run.learner, problem.num_states, problem.num_actions)
    return run, metrics, relative_error(g, run.exact)


@pytest.mark.parametrize("precision", ["float32", "bfloat16"])
def test_offline_converges_to_behaviour_q_gradient(problem, buffer, precision) -> None:
    """policy=None: a' from the buffer, so g_psi -> Q-gradient of the behaviour policy; in
    bf16 matmuls (`precision: bfloat16`) as in float32 (measured: 0.027 both)."""
    run, _, error = run_mode(problem, buffer, "offline", precision=precision)
    assert error < BOUND_EXPECTED
    g = learned_table(run.learner, problem.num_states, problem.num_actions)
    assert relative_error(g, exact_q_gradient(problem, problem.soft_optimal)) > 0.15


@pytest.mark.integration  # a 1500-iteration convergence run
def test_online_expected_converges_to_soft_optimal_q_gradient_and_score(problem, buffer) -> None:
    """a' ~ pi* taken in exact expectation; the score net regresses Eq. 5 with E_{a'~pi*}."""
    run, _, error = run_mode(problem, buffer, "online_expected", use_score_net=True)
    assert error < BOUND_EXPECTED
    S, A = problem.num_states, problem.num_actions
    pi = run.target_policy
    exact_score = run.exact - np.einsum("sa,sad->sd", pi, run.exact)[:, None, :]  # Eq. 3
    s = run.learner.score(*all_pairs(S, A)).double().numpy().reshape(S, A, -1)
    assert relative_error(s, exact_score) < BOUND_SCORE


@pytest.mark.integration  # a 1500-iteration convergence run
@pytest.mark.parametrize("precision", ["float32", "bfloat16"])
def test_online_sampled_next_actions(problem, buffer, precision) -> None:
    """a' ~ pi* sampled (one sample per transition): looser bound for the extra noise
    (measured: 0.034 float32, 0.033 bfloat16)."""
    _, _, error = run_mode(problem, buffer, "online_sampled", precision=precision)
    assert error < BOUND_SAMPLED


@pytest.mark.integration  # a 1500-iteration convergence run
def test_with_rl_step_tracks_the_improving_policy(problem, buffer) -> None:
    """Algorithm 2 with an RL step (one soft Bellman backup per iteration, pi from uniform):
    g_psi follows the improving pi to the soft-optimal Q-gradient."""
    _, metrics, error = run_mode(problem, buffer, "online_rl_step")
    assert metrics["train/policy_gap"] < 1e-8
    assert error < BOUND_EXPECTED


@pytest.mark.slow
def test_error_curves_decrease(tmp_path) -> None:
    """The curve script (docs/score.md), one seed x 4 modes x 2000 steps (the modes' other
    seeds are the convergence tests above): the error falls 5x+ from step 100 to 2000 and keeps
    falling after step 500."""
    from tests.score.ground_truth_curve import main

    results = main(["--steps", "2000", "--every", "100", "--seeds", "1", "--out", str(tmp_path)])
    assert (tmp_path / "score_ground_truth.png").stat().st_size > 10_000
    for mode, data in results["modes"].items():
        errors = np.asarray(data["errors"])
        bound = BOUND_SAMPLED if mode == "online_sampled" else BOUND_EXPECTED
        assert errors[:, -1].max() < bound, mode
        assert (errors[:, 0] > 5 * errors[:, -1]).all(), mode
        assert (errors[:, 4] > errors[:, -1]).all(), mode  # errors[:, 4] is step 500


@pytest.mark.integration  # three 3200-iteration runs
@pytest.mark.parametrize("update_every", [1, 2, 4])
def test_tracks_a_moving_reward_with_sparser_eq4_steps(problem, buffer, update_every) -> None:
    """GAC's moving target: theta drifts every 20 iterations (the exact Q-gradient moves 0.35
    relative over the run at seed 0, 0.6 at seed 1) and pi follows by one soft backup per
    iteration. g_psi with Eq. 4 steps at every `update_every`-th iteration only
    (`score.q_update_every_steps`) still tracks it (measured at the end, seeds 0/1: 0.023/0.023 at 1, 0.040/0.035 at 2, 0.055/0.042 at 4;
    0.070/0.065 at 8; with a 2.5x faster drift 0.056/0.028, 0.063/0.044, 0.087/0.056, and
    0.137/0.116 at 8: docs/score.md)."""
    run = make_tracking_run(problem, buffer, seed=0, drift=0.02)
    start = run.exact_now()
    score_learning(
        run.reward,
        run.learner,
        run.sampler,
        TRACKING_STEPS,
        policy=run.policy,
        rl_step=run.rl_step,
        update_every=update_every,
    )
    exact = run.exact_now()
    assert relative_error(start, exact) > 0.3  # the target did move (0.35; 0.6 at seed 1)
    assert run.learner.num_q_updates == -(-TRACKING_STEPS // update_every)
    g = learned_table(run.learner, problem.num_states, problem.num_actions)
    assert relative_error(g, exact) < BOUND_TRACKING
