"""Standard errors of the tabular estimates: per-trajectory scores against the exact gradient and
finite differences, identification (shift directions, normalisations), BHHH against the sandwich,
and 95% coverage of the truth by simulation for the MLE and for exact GAC."""

from __future__ import annotations

import numpy as np
import pytest

from gac.envs.gridworld import make_gridworld
from gac.estimation.inference import central_difference_jacobian
from gac.tabular import (
    Demonstrations,
    LinearReward,
    demo_log_likelihood,
    log_soft_policy,
    maxent_irl_gradient,
    sample_demonstrations,
    soft_policy,
    soft_q,
)
from gac.tabular.coverage import coverage_study, small_problem, solve_estimating_equation
from gac.tabular.inference import contrast_vector, fixed_mask, std_errors, trajectory_scores
from gac.tabular.irl import shift_directions, theta_error_after_shift
from gac.tabular.problem import TabularProblem, make_problem
from tests.tabular.conftest import make_mdp


def expert_demos(problem: TabularProblem, n: int, seed: int, length=None) -> Demonstrations:
    policy = soft_policy(soft_q(problem.mdp, problem.reward, problem.theta_true))
    return sample_demonstrations(problem.mdp, policy, n, np.random.default_rng(seed), length)


@pytest.mark.parametrize("horizon", [None, 3])
@pytest.mark.parametrize("form", ["likelihood", "q_gradient", "occupancy"])
def test_trajectory_scores_average_to_the_exact_gradient(horizon, form) -> None:
    problem = small_problem(horizon=horizon, gamma=0.9)
    demos = expert_demos(problem, 30, 0, length=None if horizon else 25)
    theta = np.array([0.2, -0.3])
    scores = trajectory_scores(problem.mdp, problem.reward, theta, demos, form)
    assert scores.shape == (30, 2)
    grad = maxent_irl_gradient(problem.mdp, problem.reward, theta, demos, form)
    np.testing.assert_allclose(scores.mean(axis=0), grad, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("discounted", [True, False])
def test_each_trajectorys_likelihood_score_is_its_log_likelihood_gradient(discounted) -> None:
    problem = small_problem(horizon=None, gamma=0.8)
    mdp, reward = problem.mdp, problem.reward
    demos = expert_demos(problem, 3, 1, length=12)
    theta = np.array([0.4, 0.1])
    scores = trajectory_scores(mdp, reward, theta, demos, "likelihood", discounted)
    for n in range(3):
        one = Demonstrations(demos.states[n : n + 1], demos.actions[n : n + 1])

        def loglik(t, one=one):
            return demo_log_likelihood(
                mdp, log_soft_policy(soft_q(mdp, reward, t)), one, discounted
            )

        fd = [(loglik(theta + e) - loglik(theta - e)) / 2e-5 for e in np.eye(2) * 1e-5]
        np.testing.assert_allclose(scores[n], fd, rtol=1e-6, atol=1e-8)


def test_central_difference_jacobian_is_exact_on_a_quadratic_and_skips_frozen() -> None:
    hess = np.array([[-2.0, 0.5, 0.1], [0.5, -1.0, 0.0], [0.1, 0.0, -3.0]])
    out = central_difference_jacobian(lambda t: hess @ t + 1.0, np.ones(3), np.array([1, 0, 2.0]))
    np.testing.assert_allclose(out[np.ix_([0, 2], [0, 2])], hess[np.ix_([0, 2], [0, 2])])
    assert np.isnan(out[1]).all() and np.isnan(out[:, 1]).all()


def test_shift_directions_find_the_gridworlds_unidentified_constant() -> None:
    features = make_gridworld().reward.features  # colour one-hots sum to 1 everywhere
    v = shift_directions(features)
    np.testing.assert_allclose(np.abs(v), [[1 / np.sqrt(3)] * 3 + [0.0]], atol=1e-12)
    assert shift_directions(small_problem().reward.features).shape == (0, 2)
    truth = np.array([0.0, -0.5, -1.0, 2.0])
    # a common shift of the colours costs nothing; an error in the goal does
    assert theta_error_after_shift(truth + [0.3, 0.3, 0.3, 0.0], truth, features) < 1e-12
    assert theta_error_after_shift(truth + [0, 0, 0, 0.2], truth, features) == pytest.approx(0.2)


def test_an_unidentified_shift_is_refused_and_a_normalisation_fixes_it() -> None:
    world = make_gridworld()
    demos = expert_demos(world, 50, 0, length=40)
    with pytest.raises(ValueError, match="singular.*not identified"):
        std_errors(world, world.theta_true, demos, "likelihood")
    se = std_errors(world, world.theta_true, demos, "likelihood", fixed=["color_0"],
                    contrasts={"goal_over_color_2": {"goal": 1.0, "color_2": -1.0}})  # fmt: skip
    sandwich = np.array(se["std_err_sandwich"])
    assert np.isnan(sandwich[0]) and np.all(sandwich[1:] > 0)
    assert se["std_err_bhhh"] is None and "plain likelihood" in se["std_err_bhhh_note"]
    contrast = se["contrasts"]["goal_over_color_2"]
    assert contrast["value"] == pytest.approx(3.0) and contrast["std_err_sandwich"] > 0


def test_fixed_parameters_and_contrasts_name_unknown_entries() -> None:
    names = ("a", "b", "c")
    np.testing.assert_array_equal(fixed_mask(names, ["b", 2]), [False, True, True])
    with pytest.raises(ValueError, match="'z' is not one of"):
        fixed_mask(names, ["z"])
    with pytest.raises(ValueError, match="not one of"):
        fixed_mask(names, [3])
    np.testing.assert_array_equal(contrast_vector(names, {"a": 1, "c": -2}), [1, 0, -2])
    with pytest.raises(ValueError, match="contrast uses 'z'"):
        contrast_vector(names, {"z": 1.0})


def test_bhhh_matches_the_sandwich_for_the_plain_likelihood_at_its_maximum() -> None:
    """The information equality: E[s s^T] = -E[H] for a correctly specified likelihood."""
    problem = small_problem()
    demos = expert_demos(problem, 3000, 5)
    theta = newton_solve(problem, demos, "likelihood")
    se = std_errors(problem, theta, demos, "likelihood", discounted=False)
    np.testing.assert_allclose(se["std_err_bhhh"], se["std_err_sandwich"], rtol=0.1)


def newton_solve(problem: TabularProblem, demos: Demonstrations, form: str) -> np.ndarray:
    return solve_estimating_equation(problem, demos, form, problem.theta_true, discounted=False)


# The band the 95% coverage of R = 150 replications must fall in: the coverage's own standard
# error is 0.018 there, so [0.89, 0.99] is about -3.3 / +2.2 of them.
COVERAGE_BAND = (0.89, 0.99)


@pytest.mark.parametrize("form", ["likelihood", "q_gradient"])
def test_95_percent_intervals_cover_the_truth(form) -> None:
    """150 samples of 200 four-step trajectories: the MLE (BHHH and sandwich) and exact GAC
    (moment matching by Eq. 7: the sandwich only) each cover theta* about 95% of the time
    (docs/results/tabular_coverage.json has 1000 replications)."""
    study = coverage_study(small_problem(), form, replications=150, num_trajectories=200)
    keys = ["coverage_sandwich"] + (["coverage_bhhh"] if form == "likelihood" else [])
    for key in keys:
        coverage = np.array(study[key])
        assert np.all((COVERAGE_BAND[0] <= coverage) & (coverage <= COVERAGE_BAND[1])), (
            key,
            coverage,
        )
    if form == "q_gradient":
        assert study["coverage_bhhh"] is None  # not a likelihood: no BHHH
    # the standard errors match the spread of the estimates
    np.testing.assert_allclose(study["mean_std_err_sandwich"], study["std_of_estimates"], rtol=0.2)


def test_std_errors_shrink_like_one_over_root_n() -> None:
    problem = small_problem()
    small, large = (expert_demos(problem, n, 7) for n in (400, 3600))
    se_small = std_errors(problem, newton_solve(problem, small, "likelihood"), small, "likelihood")
    se_large = std_errors(problem, newton_solve(problem, large, "likelihood"), large, "likelihood")
    ratio = np.array(se_small["std_err_sandwich"]) / np.array(se_large["std_err_sandwich"])
    np.testing.assert_allclose(ratio, 3.0, rtol=0.15)


def test_a_random_mdp_with_a_redundant_feature_is_refused() -> None:
    mdp = make_mdp(0, S=4, A=2, gamma=0.9, horizon=2)
    features = np.random.default_rng(0).normal(size=(4, 2, 2))
    features = np.concatenate([features, features[..., :1]], axis=-1)  # theta_0 and theta_2 alias
    problem = make_problem(mdp, LinearReward(features), theta_true=[0.3, -0.2, 0.1])
    demos = expert_demos(problem, 100, 0)
    with pytest.raises(ValueError, match="not identified"):
        std_errors(problem, problem.theta_true, demos, "likelihood")
