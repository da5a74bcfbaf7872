"""Standard errors of the exact MLE and of exact GAC: per-agent Bellman scores, the
finite-difference Hessian, BHHH and sandwich covariances, contrasts, and 95% coverage of the truth by simulation."""

from __future__ import annotations

import numpy as np
import pytest

from gac.algos.kw.estimators import KWProblem, ascend, gac_exact_objective, mle_objective
from gac.envs.kw.inference import (
    CONTRASTS,
    contrast_std_error,
    contrast_vector,
    log_likelihood_hessian,
    score_contributions,
    std_errors,
)
from gac.envs.kw.metrics import log_likelihood
from gac.envs.kw.params import param_index, parameter_scale
from gac.envs.kw.paths import PathRewards
from gac.envs.kw.simulate import simulate
from gac.envs.kw.solve import make_model, solve

# Free parameters of the coverage check (the other 58 held at the truth, scale 0): well identified
# from 200 agents at T = 3 (ages 16-18, 85% home). wage_white_collar.exp_school (white collar is
# chosen by 1% of agents there) has heavy-tailed MLEs at this N, so it stays frozen.
FREE = (
    "wage_blue_collar.exp_school",
    "wage_military.exp_school",
    "nonpec_military.not_any_exp_military",
    "nonpec_school.constant",
    "nonpec_home.constant",
)


@pytest.fixture(scope="module")
def tiny():
    """T = 3, experience caps 2 (560 states), the true theta and its soft-optimal solution."""
    model = make_model(horizon=3, exp_caps=2)
    return model, model.params.theta, solve(model, model.params.theta)


def _masked_scale(model, free=FREE) -> np.ndarray:
    scale = parameter_scale(model.params.names)
    keep = np.zeros(len(scale), dtype=bool)
    keep[[param_index(model.params.names, n) for n in free]] = True
    return scale * keep


def _replicate(model, sol, scale, rep, make_objective):
    """Replication `rep` of a coverage check: 200 agents simulated at the truth, then the
    estimate of `make_objective` over the free parameters (L-BFGS from the truth, <= 50
    iterations, occupancy-route gradient); returns (demos, theta_hat)."""
    truth = model.params.theta
    demos = simulate(model, sol, 200, np.random.default_rng(1000 + rep))
    problem = KWProblem(model, demos, PathRewards(model, demos), truth, scale)
    objective = make_objective(problem, form="occupancy")
    path = list(ascend(objective, truth, scale, 50, 0.0, "lbfgs"))
    return demos, (path[-1][1] if path else truth)


def test_agent_scores_sum_to_the_likelihood_gradient(tiny):
    model, theta, sol = tiny
    demos = simulate(model, sol, 50, np.random.default_rng(0))
    scores = score_contributions(model, theta, demos)
    assert scores.shape == (50, 63)
    problem = KWProblem(model, demos, PathRewards(model, demos), theta, parameter_scale(
        model.params.names))  # fmt: skip
    for form in ("q_gradient", "occupancy"):
        grad = mle_objective(problem, form=form)(theta).grad
        np.testing.assert_allclose(scores.mean(axis=0), grad, rtol=1e-9, atol=1e-12)


def test_hessian_matches_second_differences_of_the_log_likelihood(tiny):
    model, theta, sol = tiny
    demos = simulate(model, sol, 50, np.random.default_rng(1))
    scale = _masked_scale(model)
    hess = log_likelihood_hessian(model, theta, demos, scale)
    free = scale > 0
    assert np.isnan(hess[~free]).all() and np.isnan(hess[:, ~free]).all()
    v = np.where(free, np.random.default_rng(2).normal(size=63) * scale, 0.0)
    eps = 1e-2

    def total(th):
        return demos.num_agents * log_likelihood(solve(model, th), demos)

    second = (total(theta + eps * v) - 2 * total(theta) + total(theta - eps * v)) / eps**2
    h = hess[np.ix_(free, free)]
    assert v[free] @ h @ v[free] == pytest.approx(second, rel=1e-4)
    assert np.all(np.linalg.eigvalsh(h) < 0)  # concave near the truth


def test_std_errors_frozen_parameters_contrasts_and_a_given_hessian(tiny):
    model, theta, sol = tiny
    demos = simulate(model, sol, 5000, np.random.default_rng(3))
    scale = _masked_scale(model)
    out = std_errors(model, theta, demos, scale=scale)
    free = np.array(out["free"])
    assert free.sum() == len(FREE)
    for key in ("std_err_bhhh", "std_err_sandwich"):
        se = np.array(out[key])
        assert np.isnan(se[~free]).all() and (se[free] > 0).all()
    # information identity at the truth: BHHH and sandwich agree to sampling error (the wage
    # scores are heavy-tailed, so this needs thousands of agents; measured ratios 0.97-1.12 over
    # three seeds)
    ratio = np.array(out["std_err_sandwich"])[free] / np.array(out["std_err_bhhh"])[free]
    assert np.all((ratio > 0.8) & (ratio < 1.25)), ratio
    hess = log_likelihood_hessian(model, theta, demos, scale)
    again = std_errors(model, theta, demos, hessian=hess, scale=scale)
    np.testing.assert_allclose(again["std_err_sandwich"], out["std_err_sandwich"], rtol=1e-12)
    # contrasts: frozen entries are known constants; all-frozen contrasts are NaN
    cov = np.array(out["cov_bhhh"])
    school, home = (param_index(model.params.names, n) for n in FREE[3:])
    c = contrast_vector(model.params.names, {FREE[3]: 1.0, FREE[4]: -1.0})
    manual = np.sqrt(cov[school, school] + cov[home, home] - 2 * cov[school, home])
    assert contrast_std_error(cov, c) == pytest.approx(manual)
    c_frozen = contrast_vector(model.params.names, {"wage_white_collar.constant": 1.0})
    assert np.isnan(contrast_std_error(cov, c_frozen))
    first = out["contrasts"]["school_minus_home_at_16"]
    assert first["std_err_bhhh"] == pytest.approx(
        contrast_std_error(cov, contrast_vector(model.params.names, first["weights"]))
    )


@pytest.mark.integration  # a coverage replication
def test_95_percent_intervals_cover_the_truth(tiny):
    """60 replications of: simulate 200 agents (T = 3, exp_caps 2) at the truth -> exact MLE over
    the 5 FREE parameters (L-BFGS from the truth, <= 50 iterations, occupancy-route gradient) ->
    95% intervals theta_hat +- 1.96 se. Coverage of the truth averaged over the 5 parameters,
    measured: BHHH 0.970, sandwich 0.963 (per parameter 0.95-0.98 / 0.95-0.97); the two contrasts
    (frozen entries known): BHHH 1.00 / 0.97, sandwich 0.98 / 0.95. (Other seed bases: BHHH 0.973,
    0.973; sandwich 0.973, 0.970.) About 5 s."""
    model, truth, sol = tiny
    scale = _masked_scale(model)
    free = scale > 0
    hits = {"bhhh": [], "sandwich": []}
    contrast_hits = {"bhhh": [], "sandwich": []}
    for rep in range(60):
        demos, theta_hat = _replicate(model, sol, scale, rep, mle_objective)
        out = std_errors(model, theta_hat, demos, scale=scale)
        for method in hits:
            se = np.array(out[f"std_err_{method}"])[free]
            hits[method].append(np.abs(theta_hat - truth)[free] <= 1.96 * se)
            for con in out["contrasts"].values():
                c = contrast_vector(model.params.names, con["weights"])
                err = abs(con["value"] - c @ truth)
                contrast_hits[method].append(err <= 1.96 * con[f"std_err_{method}"])
    for method in hits:
        coverage = float(np.mean(hits[method]))
        assert 0.85 <= coverage <= 1.0, (method, coverage)
        assert np.mean(contrast_hits[method]) >= 0.8, method


# ----- exact GAC: the discounted log-likelihood's maximiser (sandwich only) -----------------------
def test_discounted_scores_and_hessian_are_those_of_gacs_objective(tiny):
    model, theta, sol = tiny
    demos = simulate(model, sol, 50, np.random.default_rng(3))
    scores = score_contributions(model, theta, demos, discounted=True)
    problem = KWProblem(model, demos, PathRewards(model, demos), theta, parameter_scale(
        model.params.names))  # fmt: skip
    for form in ("q_gradient", "occupancy"):
        grad = gac_exact_objective(problem, form=form)(theta).grad
        np.testing.assert_allclose(scores.mean(axis=0), grad, rtol=1e-9, atol=1e-12)
    scale = _masked_scale(model)
    free = scale > 0
    hess = log_likelihood_hessian(model, theta, demos, scale, discounted=True)
    v = np.where(free, np.random.default_rng(4).normal(size=63) * scale, 0.0)
    eps = 1e-2

    def total(th):
        return demos.num_agents * log_likelihood(solve(model, th), demos, discount=model.delta)

    second = (total(theta + eps * v) - 2 * total(theta) + total(theta - eps * v)) / eps**2
    assert v[free] @ hess[np.ix_(free, free)] @ v[free] == pytest.approx(second, rel=1e-4)
    plain = log_likelihood_hessian(model, theta, demos, scale)
    assert not np.allclose(hess[np.ix_(free, free)], plain[np.ix_(free, free)])


@pytest.mark.integration  # a coverage replication
def test_gac_std_errors_are_sandwich_only_and_cover_the_truth(tiny):
    """60 replications as in the MLE check, the estimate now exact GAC's (the discounted
    log-likelihood's maximiser, L-BFGS from the truth): BHHH is not reported (None, with a
    note), the sandwich's 95% intervals cover the truth 0.960 of the time over the 5 FREE
    parameters (measured; per parameter 0.93-0.97). About 5 s."""
    model, truth, sol = tiny
    scale = _masked_scale(model)
    free = scale > 0
    hits = []
    for rep in range(60):
        demos, theta_hat = _replicate(model, sol, scale, rep, gac_exact_objective)
        out = std_errors(model, theta_hat, demos, scale=scale, discounted=True)
        assert out["std_err_bhhh"] is None and out["cov_bhhh"] is None
        assert "BHHH" in out["std_err_bhhh_note"]
        assert all(c["std_err_bhhh"] is None for c in out["contrasts"].values())
        se = np.array(out["std_err_sandwich"])[free]
        hits.append(np.abs(theta_hat - truth)[free] <= 1.96 * se)
    coverage = float(np.mean(hits))
    assert 0.85 <= coverage <= 1.0, coverage


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (["algo=mle"], "bhhh+sandwich"),
        (["algo=gac", "score=exact"], "sandwich"),
        (["algo=gac", "score=exact", "algo.kw.l2=0.01"], "reason"),
        (["algo=gac", "score=learned_kw"], "none"),
        (["algo=gcl"], "none"),
    ],
)
def test_the_workspace_writes_the_standard_errors_each_estimator_has(overrides, expected):
    """Through the real configs (the tiny model, its 5 FREE parameters): mle gets BHHH and
    sandwich, exact gac the sandwich (BHHH None, with the note), a ridge prior a reason, the
    others none."""
    from gac.workspaces.kw import KWWorkspace
    from tests.conftest import compose_train

    cfg = compose_train(["env=kw_mil", "env.horizon=3", "env.exp_caps=2", "env.num_demos=200",
                         "progress=false", *overrides])  # fmt: skip
    ws = KWWorkspace(cfg, "/nonexistent")  # nothing is written: _std_errors only computes
    ws.problem = ws.problem._replace(scale=_masked_scale(ws.model))
    out = ws._std_errors(ws.theta_true)
    free = ws.problem.scale > 0
    if expected == "none":
        assert out == {}
    elif expected == "reason":
        assert set(out) == {"std_errors"} and "l2" in out["std_errors"]
    else:
        assert np.all(np.array(out["std_err_sandwich"])[free] > 0)
        assert out["num_agents"] == 200 and set(out["contrasts"]) == set(CONTRASTS)
        if expected == "sandwich":
            assert out["std_err_bhhh"] is None and "BHHH" in out["std_err_bhhh_note"]
        else:
            assert np.all(np.array(out["std_err_bhhh"])[free] > 0)
            assert "std_err_bhhh_note" not in out


def test_std_errors_are_added_to_a_finished_runs_theta_json(tmp_path) -> None:
    """`gac-evaluate std_errors=true`'s step (`KWWorkspace.add_std_errors`): a run trained
    without them gets the same errors as one trained with them, the estimate kept as it was."""
    import json

    from gac.workspaces.kw import KWWorkspace
    from tests.conftest import compose_train

    base = ["env=kw_mil", "env.horizon=3", "env.exp_caps=2", "env.num_demos=200", "progress=false"]
    runs = {}
    for flag in ("true", "false"):
        ws = KWWorkspace(compose_train([*base, f"algo.kw.std_errors={flag}"]), tmp_path / flag)
        ws.problem = ws.problem._replace(scale=_masked_scale(ws.model))
        ws.run_dir.mkdir()
        ws._write_theta(ws.theta_true + 0.01 * ws.problem.scale)
        runs[flag] = ws
    before = json.loads((tmp_path / "false" / "theta.json").read_text())
    assert "std_err_sandwich" not in before
    added = runs["false"].add_std_errors()
    after = json.loads((tmp_path / "false" / "theta.json").read_text())
    trained = json.loads((tmp_path / "true" / "theta.json").read_text())
    assert after == trained and set(after) == set(before) | set(added)
    assert all(after[k] == v for k, v in before.items())  # the estimate, truth and start kept
    assert added["std_err_bhhh"] is None and "BHHH" in added["std_err_bhhh_note"]  # exact gac


def test_gac_evaluate_std_errors_through_the_cli(tmp_path, cli) -> None:
    """A trained mle run gets its errors (or their reason) in theta.json and evaluation.json;
    a GCL run, which has none, gets one error line."""
    import json

    from gac.workspace import make_workspace
    from tests.conftest import compose_train

    base = ["env=kw_edu", "env.horizon=3", "env.num_demos=30", "progress=false", "num_steps=4"]
    for algo in ("mle", "gcl"):
        make_workspace(compose_train([*base, f"algo={algo}", "++algo.kw.std_errors=false"]),
                       tmp_path / algo).train()  # fmt: skip
    command = ["num_episodes=5", "std_errors=true"]
    out = cli("gac-evaluate", [*command, f"run={tmp_path / 'mle'}"])
    assert out.returncode == 0, out.stderr
    theta = json.loads((tmp_path / "mle" / "theta.json").read_text())
    evaluation = json.loads((tmp_path / "mle" / "evaluation.json").read_text())
    assert evaluation["std_errors"] and set(evaluation["std_errors"]) <= set(theta)
    out = cli("gac-evaluate", [*command, f"run={tmp_path / 'gcl'}"])
    assert out.returncode != 0 and "Traceback" not in out.stderr
    errors = [line for line in out.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "mle and gac with score=exact" in errors[0]
