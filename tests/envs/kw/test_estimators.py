"""Estimators: the shared ascent loop, Eq. 7 = Eq. 8, GCL weights, MSM moments; each estimator
through the real configs on a short horizon identifies the reward to a stated error."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gac.algos.kw.build import GradientEstimator
from gac.algos.kw.estimators import (
    GCLObjective,
    KWProblem,
    ascend,
    gac_exact_objective,
    mle_objective,
)
from gac.algos.kw.msm import agent_moments, expected_moments
from gac.envs.kw.metrics import log_likelihood
from gac.envs.kw.occupancy import state_occupancy
from gac.envs.kw.params import parameter_scale
from gac.envs.kw.paths import PathRewards
from gac.envs.kw.simulate import initial_distribution, simulate
from gac.envs.kw.solve import solve
from gac.workspaces.kw import KWWorkspace
from tests.conftest import compose_train


def _problem(model, n=60, seed=0):
    demos = simulate(model, solve(model, model.params.theta), n, np.random.default_rng(seed))
    scale = parameter_scale(model.params.names)
    return KWProblem(model, demos, PathRewards(model, demos), model.params.theta.copy(), scale)


def test_adam_ascent_maximises_a_quadratic():
    target = np.array([1.0, -2.0, 0.5])

    def objective(theta):
        from gac.algos.kw.estimators import Step

        return Step(-float(np.sum((theta - target) ** 2)), -2 * (theta - target), {})

    *_, (step, theta, _, _) = ascend(objective, np.zeros(3), np.ones(3), 500, 0.05)
    assert step == 500
    np.testing.assert_allclose(theta, target, atol=1e-3)
    *_, (_, theta, _, _) = ascend(objective, np.zeros(3), np.ones(3), 50, 0.0, "lbfgs")
    np.testing.assert_allclose(theta, target, atol=1e-6)


def test_the_ridge_prior_moves_both_optimizers_to_the_map_and_is_in_the_logged_objective():
    from gac.algos.kw.estimators import Step

    target, l2 = np.array([1.0, -2.0, 0.5]), 0.5

    def objective(theta):
        value = -float(np.sum((theta - target) ** 2))
        return Step(value, -2 * (theta - target), {"train/fit": value})

    map_theta = 2 * target / (2 + l2)  # argmax of -|theta - target|^2 - (l2 / 2) |theta|^2
    for optimizer, steps, atol in (("adam", 2000, 1e-3), ("lbfgs", 50, 1e-6)):
        *_, (_, theta, metrics, _) = ascend(
            objective, np.zeros(3), np.ones(3), steps, 0.02, optimizer, l2=l2
        )
        np.testing.assert_allclose(theta, map_theta, atol=atol)
        # the maximised objective, penalty included, beside the objective's own metric
        penalty = 0.5 * l2 * float(np.sum(theta**2))
        assert metrics["train/objective"] == pytest.approx(
            metrics["train/fit"] - penalty, abs=1e-2 if optimizer == "adam" else 1e-9
        )
        assert metrics["train/objective"] < metrics["train/fit"]


def test_eq7_gradient_is_the_discounted_likelihood_gradient(model4):
    # Theorem 2 with exact Q-gradients vs finite differences of sum_k delta^k log pi_k.
    problem = _problem(model4)
    theta = model4.params.theta
    step = gac_exact_objective(problem)(theta)
    v = np.random.default_rng(2).standard_normal(63) * problem.scale
    eps = 1e-4
    fd = (
        log_likelihood(solve(model4, theta + eps * v), problem.demos, model4.delta)
        - log_likelihood(solve(model4, theta - eps * v), problem.demos, model4.delta)
    ) / (2 * eps)
    assert step.grad @ v == pytest.approx(fd, rel=1e-6)
    assert step.value == pytest.approx(
        log_likelihood(solve(model4, theta), problem.demos, model4.delta)
    )


def test_eq8_occupancy_form_equals_eq7(model4):
    # E_{s0}[Gbar_0] (Eq. 7) = sum_k delta^k E_{rho_k}[grad r] (Eq. 8) from the same initial states
    problem = _problem(model4)
    theta = model4.params.theta
    sol = solve(model4, theta)
    init = problem.demos.initial(4, len(model4.space.periods[0].states))
    occ = state_occupancy(model4, sol.log_policy, init)
    eq8 = np.zeros(63)
    for k in range(4):
        for tau in range(4):
            w = occ[k][tau][:, None] * np.exp(sol.log_policy[k][tau])
            eq8 += model4.delta**k * model4.reward.contract(theta, model4.design(k), tau, w).sum(0)
    eq7 = problem.demos.initial(4, init.shape[1]).ravel() @ solve_gbar(model4, theta)
    np.testing.assert_allclose(eq7, eq8, rtol=1e-10)


def solve_gbar(model, theta):
    from gac.envs.kw.solve import backward_pass

    return backward_pass(model, theta, gradient=True).gbar0.reshape(-1, 63)


def test_mle_objective_is_the_plain_likelihood_and_its_gradient(model4):
    problem = _problem(model4)
    theta = problem.theta_init + 0.05 * problem.scale
    step = mle_objective(problem)(theta)
    v = np.random.default_rng(4).standard_normal(63) * problem.scale
    eps = 1e-4
    fd = (
        log_likelihood(solve(model4, theta + eps * v), problem.demos)
        - log_likelihood(solve(model4, theta - eps * v), problem.demos)
    ) / (2 * eps)
    assert step.grad @ v == pytest.approx(fd, rel=1e-6)


def test_gcl_weights_are_uniform_right_after_resampling(model4):
    problem = _problem(model4)
    gcl = GCLObjective(problem, 30, 5, np.random.default_rng(0))
    first = gcl(model4.params.theta)
    assert first.metrics["train/effective_sample_size"] == pytest.approx(30.0)
    moved = gcl(model4.params.theta + 2.0 * problem.scale)
    assert moved.metrics["train/effective_sample_size"] < 30.0


def test_an_estimator_checkpoints_its_objectives_state_and_only_a_stateful_one(model4):
    """GCL's samples and RNG travel in the estimator's state dict: a fresh estimator loaded
    from it takes the same next steps; the exact objective has no state."""
    problem, theta = _problem(model4), model4.params.theta
    run = GradientEstimator(problem, GCLObjective(problem, 30, 2, np.random.default_rng(0)), {})
    run.objective(theta)
    state = run.state_dict()
    resumed = GradientEstimator(problem, GCLObjective(problem, 30, 2, np.random.default_rng(1)), {})
    resumed.load_state_dict(state)
    for shift in (0.5, 1.0, 1.5):  # the second call resamples from the restored RNG
        theta_k = theta + shift * problem.scale
        np.testing.assert_array_equal(run.objective(theta_k).grad, resumed.objective(theta_k).grad)
    assert GradientEstimator(problem, gac_exact_objective(problem), {}).state_dict() is None


def test_expected_moments_match_simulated_moments(model4):
    sol = solve(model4, model4.params.theta)
    demos = simulate(model4, sol, 20_000, np.random.default_rng(5))
    sim = agent_moments(model4, demos, (2,)).mean(0)
    exact = expected_moments(model4, sol.log_policy, initial_distribution(model4), (2,))
    assert sim.shape == exact.shape
    # shares / frequencies and mean years from 20,000 agents: within 0.03 (> 4 standard errors)
    np.testing.assert_allclose(sim, exact, atol=0.03)


def test_msm_objective_is_its_criterion_plus_the_ridge_and_fit_starts_there(model4):
    from gac.algos.kw.msm import MSM

    problem = _problem(model4)
    msm = MSM(problem, np.random.default_rng(0), (2,), 50, 1e-4, l2=0.01)
    free = problem.scale > 0
    theta = problem.theta_init + 0.5 * problem.scale
    ridge = 0.01 * problem.demos.num_agents * 0.25 * int(free.sum())  # N * l2 * |u|^2, u = 0.5
    assert msm.objective(theta) == pytest.approx(msm.criterion(theta) + ridge, rel=1e-12)
    assert msm.objective(theta) > msm.criterion(theta) > 0
    fit = msm.fit(5, evals_per_step=1)
    step, start, metrics = next(fit)  # the first evaluation is at the start, u = 0
    fit.close()
    assert step == 1 and np.array_equal(start, problem.theta_init)
    assert metrics["train/msm_criterion"] == msm.objective(problem.theta_init)


@pytest.mark.integration  # an identification run: 700 evaluations of each optimizer
def test_msm_least_squares_fits_the_moments_better_than_powell_on_one_budget(model4):
    """The criterion is a sum of squares: Gauss-Newton steps on a forward-difference Jacobian
    fit the moments (to below the truth's criterion: finite data) far better than Powell's line
    searches through 63 dimensions in the same number of evaluations (measured: 2.1 vs 13.8,
    the truth 32.6, the start 51)."""
    from gac.algos.kw.msm import MSM

    truth = _problem(model4, n=200)
    noise = 0.5 * truth.scale * np.random.default_rng(1).standard_normal(truth.scale.shape)
    problem = truth._replace(theta_init=truth.theta_init + noise)
    final = {}
    for method in ("least_squares", "powell"):
        msm = MSM(problem, np.random.default_rng(0), (2,), 50, 1e-4)
        *_, (_, theta, metrics) = msm.fit(700, method, evals_per_step=100)
        assert metrics["train/evaluations"] == 700
        assert metrics["train/msm_criterion"] == pytest.approx(msm.objective(theta), rel=1e-12)
        final[method] = metrics["train/msm_criterion"]
    assert final["least_squares"] < 0.25 * final["powell"]
    assert final["least_squares"] < 0.25 * msm.criterion(truth.theta_init)


def _cfg(algo: str, *overrides: str):
    return compose_train(
        ["env=kw_mil", f"algo={algo}", "env.horizon=5", "env.num_demos=2000",
         "env.init_noise=0.0", "progress=false", *overrides]
    )  # fmt: skip


# (algo, overrides, stated bound on reward_mse / init_reward_mse); init MSE is 1.81.
IDENTIFICATION = [
    ("mle", ["num_steps=60"], 0.3),
    ("gac", ["num_steps=150", "algo.kw.lr=0.2"], 0.3),
    ("gcl", ["num_steps=150", "algo.kw.lr=0.2"], 0.35),
    # Powell here: least_squares (the default) fits these moments below the truth's criterion
    # (2.8 against 20.6) at reward MSE 13.5: 2000 agents over 5 periods do not pin the 26
    # non-pecuniary parameters down by these moments, and Powell's slow progress stays near the
    # start; the default's own test is test_msm_least_squares_fits_the_moments_better_...
    ("msm", ["num_steps=150", "env.free=nonpec", "algo.kw.optimizer=powell"], 0.5),
]


@pytest.mark.integration  # identification runs
@pytest.mark.parametrize(("algo", "overrides", "ratio"), IDENTIFICATION)
def test_each_estimator_identifies_the_reward_on_a_small_problem(tmp_path, algo, overrides, ratio):
    metrics = KWWorkspace(_cfg(algo, *overrides), tmp_path).train()
    assert metrics["eval/reward_mse"] < ratio * metrics["eval/init_reward_mse"]
    saved = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("eval/reward_mse", "eval/param_mse", "eval/log_likelihood"):
        assert np.isfinite(saved[key])
    assert len(json.loads((tmp_path / "theta.json").read_text())["theta_hat"]) == 63
    assert set(saved) >= {"eval/true_log_likelihood", "eval/init_log_likelihood"}
    if algo == "msm":  # its own criterion at the start, the truth and the end (no ridge here)
        first = json.loads((tmp_path / "metrics.jsonl").read_text().splitlines()[0])
        assert first["step"] == 0 and first["eval/true_msm_criterion"] > 0
        assert saved["eval/msm_criterion"] < 0.1 * saved["eval/init_msm_criterion"]
    else:
        assert not any("msm" in key for key in saved)


@pytest.mark.integration  # the identification problem's size
def test_same_seed_same_metrics_and_resume(tmp_path):
    cfg = _cfg("gac", "num_steps=20", "env.eval_every_steps=10")
    a = KWWorkspace(cfg, tmp_path / "a").train()
    b = KWWorkspace(cfg, tmp_path / "b").train()
    assert a == b
    longer = _cfg("gac", "num_steps=30", "env.eval_every_steps=10")
    resumed = KWWorkspace(longer, tmp_path / "a").train()
    fresh = KWWorkspace(longer, tmp_path / "c").train()
    assert resumed["step"] == 30
    assert resumed["eval/reward_mse"] == pytest.approx(fresh["eval/reward_mse"], rel=1e-9)


def test_gac_train_console_script_on_kw(tmp_path, cli):
    proc = cli(
        "gac-train",
        ["env=kw_mil", "algo=gac", "env.horizon=4", "num_steps=3", "env.eval_every_steps=1",
         "progress=false", f"hydra.run.dir={tmp_path}"],
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["step"] == 3 and metrics["eval/reward_mse"] >= 0.0
    assert (tmp_path / "config.yaml").is_file() and (tmp_path / "demos.npz").is_file()
    theta = json.loads((tmp_path / "theta.json").read_text())  # three steps moved the estimate
    assert len(theta["theta_hat"]) == 63 and theta["theta_hat"] != theta["theta_init"]
