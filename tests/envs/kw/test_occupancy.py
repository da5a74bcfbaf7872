"""The occupancy (adjoint) route, Theorem 2's Eq. 8: one backward solve + one forward pass give
the same 63-dim gradient as Eq. 7 with exact Q-gradients, for GAC's discounted likelihood and for
the plain likelihood (MLE); the forward measure and the contraction on their own."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from gac.algos.kw.estimators import KWProblem, gac_exact_objective, mle_objective
from gac.envs.kw.occupancy import (
    discounted_occupancy,
    expected_reward_gradient,
    likelihood_sources,
    occupancy_flows,
    state_occupancy,
)
from gac.envs.kw.params import edit_theta, parameter_scale
from gac.envs.kw.paths import PathRewards
from gac.envs.kw.simulate import simulate
from gac.envs.kw.solve import make_model, solve

CONF = Path(__file__).resolve().parents[3] / "conf" / "env"
TOL = 1e-8  # relative max-abs difference over the 63 entries (measured <= 2e-15)


def _problem(env: str, horizon: int, caps: int = 2, n: int = 100, seed: int = 0) -> KWProblem:
    """A kw_edu / kw_mil-like problem: the env's true theta (its YAML theta_edits), n demos, and
    theta_init = theta* + 2 * scale * N(0, 1) as the workspace draws it with init_noise 2."""
    model = make_model(horizon=horizon, exp_caps=caps)
    edits = OmegaConf.to_container(OmegaConf.load(CONF / f"{env}.yaml").theta_edits)
    truth = edit_theta(model.params.theta, model.params.names, edits)
    demos = simulate(model, solve(model, truth), n, np.random.default_rng(seed))
    scale = parameter_scale(model.params.names)
    theta_init = model.params.theta + 2.0 * scale * np.random.default_rng(seed + 1).normal(size=63)
    return KWProblem(model, demos, PathRewards(model, demos), theta_init, scale)


def _rel_diff(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("env", ["kw_edu", "kw_mil"])
@pytest.mark.parametrize("horizon", [3, 5, 8])
@pytest.mark.parametrize("make", [gac_exact_objective, mle_objective], ids=["gac", "mle"])
def test_occupancy_route_equals_q_gradient_route(env, horizon, make):
    problem = _problem(env, horizon)
    q_form, occ_form = make(problem, form="q_gradient"), make(problem, form="occupancy")
    perturbed = problem.theta_init + problem.scale * np.random.default_rng(7).normal(size=63)
    for theta in (problem.theta_init, perturbed):
        ref, occ = q_form(theta), occ_form(theta)
        assert _rel_diff(occ.grad, ref.grad) < TOL
        assert occ.value == pytest.approx(ref.value, rel=1e-12)
        assert occ.metrics.keys() == ref.metrics.keys()


def test_discounted_occupancy_sums_to_delta_to_the_k_and_matches_state_occupancy():
    problem = _problem("kw_mil", 8, caps=3)
    model = problem.model
    sol = solve(model, problem.theta_init)
    init = problem.demos.initial(model.num_types, len(model.space.periods[0].states))
    occ = discounted_occupancy(model, sol.log_policy, init)
    undiscounted = state_occupancy(model, sol.log_policy, init)
    assert len(occ) == model.horizon
    for k, (d, ref) in enumerate(zip(occ, undiscounted, strict=True)):
        assert d.sum() == pytest.approx(model.delta**k, rel=1e-12)
        np.testing.assert_allclose(d, model.delta**k * ref, rtol=1e-12, atol=1e-15)


def test_contraction_equals_the_reward_jacobian_summed(model4):
    theta = model4.params.theta + 0.3 * parameter_scale(model4.params.names)
    k = 3
    n = len(model4.space.periods[k].states)
    weights = np.random.default_rng(3).random((model4.num_types, 5, n))
    ref = sum(
        model4.reward.contract_t(theta, model4.design(k), tau, weights[tau].T).sum(axis=1)
        for tau in range(model4.num_types)
    )
    got = expected_reward_gradient(model4, theta, k, weights)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)


def test_plain_likelihood_sources_are_signed_and_demos_must_cover_the_horizon(model4):
    problem = _problem("kw_edu", 4)
    src = likelihood_sources(model4, problem.demos, discounted=False)
    assert src[0].sum() == pytest.approx(-1.0)
    for k in range(1, 4):
        assert src[k].sum() == pytest.approx(model4.delta - 1.0)
    assert list(likelihood_sources(model4, problem.demos, discounted=True)) == [0]
    short = problem.demos._replace(state=problem.demos.state[:, :3])
    with pytest.raises(ValueError, match="periods"):
        likelihood_sources(model4, short, discounted=True)
    sol = solve(model4, model4.params.theta)
    with pytest.raises(ValueError, match="shape"):
        next(occupancy_flows(model4, sol.log_policy, {0: np.ones((4, 3))}))
    with pytest.raises(ValueError, match="form"):
        gac_exact_objective(problem, form="adjoint")


@pytest.mark.parametrize("algo", ["gac", "mle"])
def test_the_two_forms_agree_through_the_real_configs(tmp_path, algo) -> None:
    """`algo.kw.form=occupancy` (the default) and `q_gradient` give the same estimate."""
    from gac.workspace import make_workspace
    from tests.conftest import compose_train

    base = ["env=kw_edu", "env.horizon=4", "env.exp_caps=2", "env.num_demos=50", "num_steps=3",
            f"algo={algo}", "algo.kw.optimizer=adam", "algo.kw.std_errors=false",
            "progress=false"]  # fmt: skip
    thetas = {}
    for form in ("occupancy", "q_gradient"):
        ws = make_workspace(compose_train([*base, f"algo.kw.form={form}"]), tmp_path / form)
        assert ws.cfg.algo.kw.form == form
        ws.train()
        thetas[form] = np.array(
            json.loads((tmp_path / form / "theta.json").read_text())["theta_hat"]
        )
    scale = np.abs(thetas["q_gradient"]).max()
    assert np.abs(thetas["occupancy"] - thetas["q_gradient"]).max() <= 1e-8 * scale


def test_table1_full_composes_the_full_horizon() -> None:
    from hydra import compose, initialize_config_dir

    from tests.conftest import CONF_DIR

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose("train", ["experiment=table1_full", "env=kw_mil", "algo=mle"],
                      return_hydra_config=True)  # fmt: skip
    assert cfg.env.horizon == 30 and cfg.env.name == "kw_mil" and cfg.algo.kw.form == "occupancy"
    assert cfg.hydra.sweeper.params.algo == "gac,mle,gcl,msm"
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        msm = compose("train", ["experiment=table1_full", "env=kw_edu", "algo=msm"])
        gcl10 = compose(
            "train",
            ["experiment=table1_full", "env=kw_edu", "algo=gcl", "protocol.horizons.gcl=10"],
        )
    assert msm.env.horizon == 20 and gcl10.env.horizon == 10  # horizons per algorithm
    assert gcl10.protocol.horizons.gac == 50 and gcl10.protocol.horizons.gcl == 10
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        gac = compose("train", ["experiment=table1_full", "env=kw_edu", "algo=gac"])
        learned = compose(
            "train",
            ["experiment=table1_full", "env=kw_edu", "algo=gac", "score=learned_kw",
             "protocol.optimizers.gac=adam"],
        )  # fmt: skip
    optimizers = {c.algo.name: c.algo.kw.optimizer for c in (cfg, msm, gcl10, gac)}
    assert optimizers == {"mle": "lbfgs", "msm": "least_squares", "gcl": "adam", "gac": "lbfgs"}
    assert learned.algo.kw.optimizer == "adam" and not gac.algo.kw.std_errors
    assert {c.algo.kw.l2 for c in (cfg, msm, gcl10, gac, learned)} == {0.0025}  # one prior


@pytest.mark.parametrize("overrides", [["algo=gcl"], ["algo=gac", "score=learned_kw"]])
def test_stochastic_gradients_refuse_lbfgs(tmp_path, overrides) -> None:
    from gac.workspace import make_workspace
    from tests.conftest import compose_train

    cfg = compose_train(["env=kw_edu", "env.horizon=3", *overrides, "algo.kw.optimizer=lbfgs"])
    with pytest.raises(ValueError, match="needs algo.kw.optimizer=adam"):
        make_workspace(cfg, tmp_path)
