"""GAC with learned Q-gradients on Keane-Wolpin (gac.algos.kw.learned), and exact resume of the
estimators that carry their own state (GCL's samples and RNG, the learned networks)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from gac.algos.kw.estimators import KWProblem
from gac.algos.kw.learned import LearnedGACObjective, eq7_direction, kw_transitions
from gac.envs.kw.params import parameter_scale
from gac.envs.kw.paths import PathRewards
from gac.envs.kw.simulate import simulate
from gac.envs.kw.solve import ScoreQuery, backward_pass, make_model, solve
from gac.run.logging import read_metrics
from gac.workspaces.kw import KWWorkspace
from tests.conftest import compose_train

SMALL_NET = {"hidden_dim": 64, "hidden_depth": 2, "lr_q_gradient": 1e-3, "alpha_g": 0.1}


@pytest.fixture(scope="module")
def model3():
    return make_model(horizon=3)


def _problem(model, n, seed=0):
    theta = model.params.theta
    demos = simulate(model, solve(model, theta), n, np.random.default_rng(seed))
    scale = parameter_scale(model.params.names)
    return KWProblem(model, demos, PathRewards(model, demos), theta.copy(), scale)


def test_transitions_carry_terminal_and_next_action(model3):
    problem = _problem(model3, 7)
    data = kw_transitions(model3, problem.demos)
    assert data.obs.shape == (21, 25) and data.action.shape == (21, 5)
    np.testing.assert_array_equal(data.discount.squeeze(1).numpy(), np.tile([1.0, 1.0, 0.0], 7))
    # next_obs / next_action of period k are obs / action of period k + 1 (same agent)
    torch.testing.assert_close(data.next_obs[0], data.obs[1])
    torch.testing.assert_close(data.next_action[1], data.action[2])
    assert data.obs[0, 0] == 0.0 and data.obs[2, 0] == 2.0  # the period is input 0
    np.testing.assert_array_equal(data.initial, np.arange(7) * 3)


def test_learned_q_gradients_match_the_exact_ones(model3):
    # A fixed policy (soft-optimal for theta*) and plenty of samples: g_E (expert's next action,
    # 2000 demos) and g_L (2000 rollouts, exact E_{a'~pi}) after 1000 Eq. 4 steps vs Theorem 1's
    # exact G_0(s0, a0) and Gbar_0(s0) = E_{a~pi} G_0(s0, a), scaled coordinates.
    problem = _problem(model3, 2000)
    theta, scale = problem.theta_init, problem.scale
    obj = LearnedGACObjective(
        problem, np.random.default_rng(1), SMALL_NET, num_rollouts=2000, batch_size=256
    )
    sol = solve(model3, theta)
    obj.resample(sol)
    obj.score_steps(theta, sol, 1000)
    g_e, g_l = (g.double().numpy() for g in obj.initial_q_gradients(sol))
    d = problem.demos
    query = ScoreQuery(np.zeros_like(d.type_id), d.type_id, d.state[:, 0], d.action[:, 0])
    exact = backward_pass(model3, theta, gradient=True, query=query)
    exact_e, exact_l = exact.query_g * scale, exact.query_gbar * scale

    def rel(a, b):
        return np.linalg.norm(a - b) / np.linalg.norm(b)

    # Relative Frobenius errors over the 2000 initial state-actions, measured 0.11 (expert:
    # sampled next actions make its targets noisy) and 0.054 (learner); of the means over them
    # (what Eq. 7 uses) 0.064 and 0.033. Bounds: about 1.8x the measured values.
    assert rel(g_e, exact_e) < 0.2
    assert rel(g_l, exact_l) < 0.1
    assert rel(g_e.mean(0), exact_e.mean(0)) < 0.12
    assert rel(g_l.mean(0), exact_l.mean(0)) < 0.06
    # Eq. 7 from the learned gradients is in theta units, 1 / sigma, 0 on frozen parameters
    frozen = scale.copy()
    frozen[:3] = 0.0
    direction = eq7_direction(torch.ones(2, 63), torch.zeros(2, 63), frozen, 2.0)
    assert np.all(direction[:3] == 0.0)
    np.testing.assert_allclose(direction[3:], 0.5 / frozen[3:])


def _cfg(algo: str, *overrides: str):
    return compose_train(
        ["env=kw_edu", f"algo={algo}", "env.horizon=4", "env.num_demos=2000",
         "env.init_noise=2.0", "progress=false", *overrides]
    )  # fmt: skip


def _learned(**changes: object) -> list[str]:
    """score=learned_kw overrides for T = 4 (a small net, a short warmup; the networks' settings
    under score.*, the schedule under algo.kw.learned), with `changes` to `algo.kw.learned`."""
    learned = {"warmup_steps": 400, "num_score_steps": 10, "num_rollouts": 2000, **changes}
    return [
        "score=learned_kw",
        "algo.kw.lr=0.2",
        "score.lr_q_gradient=1e-3",
        "score.hidden_dim=64",
        "score.alpha_g=0.1",
        *(f"algo.kw.learned.{k}={v}" for k, v in learned.items()),
    ]


@pytest.mark.integration  # an identification run
def test_learned_gac_through_the_real_configs_reduces_the_reward_mse(tmp_path):
    cfg = _cfg("gac", "num_steps=60", *_learned(compare_exact="true"))
    metrics = KWWorkspace(cfg, tmp_path).train()
    # stated bound: below 0.3 x the start's reward MSE (measured 0.14 x, from 0.535)
    assert metrics["eval/reward_mse"] < 0.3 * metrics["eval/init_reward_mse"]
    rows = [r for r in read_metrics(tmp_path / "metrics.jsonl") if "train/cos_exact" in r]
    cosines = np.array([r["train/cos_exact"] for r in rows])
    # the learned Eq. 7 direction against the exact one (compare_exact): measured cos >= 0.94
    # over the first 8 steps, median 0.84 over the first 40; near the optimum the direction
    # shrinks to the size of the learning noise and the cosine wanders (late steps -0.7..0.9)
    assert len(cosines) == 60
    assert cosines[:5].min() > 0.9
    assert np.median(cosines[:40]) > 0.7
    assert metrics["step"] == 60 and np.isfinite(metrics["eval/log_likelihood"])
    assert (tmp_path / "metrics.json").is_file() and (tmp_path / "theta.json").is_file()


@pytest.mark.parametrize(
    ("algo", "overrides"),
    [
        ("gcl", ("algo.kw.resample_every=4", "algo.kw.num_samples=50")),
        ("gac", _learned(warmup_steps=20, num_score_steps=2, num_rollouts=200, resample_every=3)),
    ],
)
def test_resumed_run_equals_an_uninterrupted_one(tmp_path, algo, overrides):
    # The checkpoint at step 10 falls inside a sampling window (GCL: every 4 steps; learned:
    # rollouts every 3), so a resume must restore the samples, the RNG and the networks.
    short = _cfg(algo, "num_steps=10", "env.eval_every_steps=5", *overrides)
    longer = _cfg(algo, "num_steps=16", "env.eval_every_steps=5", *overrides)
    KWWorkspace(short, tmp_path / "a").train()
    resumed = KWWorkspace(longer, tmp_path / "a").train()
    fresh = KWWorkspace(longer, tmp_path / "b").train()
    assert resumed["step"] == 16
    assert resumed["eval/reward_mse"] == pytest.approx(fresh["eval/reward_mse"], rel=1e-12)
    assert resumed["eval/param_mse"] == pytest.approx(fresh["eval/param_mse"], rel=1e-12)


def test_use_target_reads_the_target_networks(model3):
    # alpha_g = 1 copies g_psi into bar g_psi after every step: both evaluations agree exactly;
    # with alpha_g < 1 they differ (the target lags).
    problem = _problem(model3, 50)
    sol = solve(model3, problem.theta_init)
    out = {}
    for alpha, use_target in ((1.0, False), (1.0, True), (0.1, True)):
        net = {**SMALL_NET, "alpha_g": alpha}
        obj = LearnedGACObjective(
            problem, np.random.default_rng(3), net, num_rollouts=50, use_target=use_target
        )
        obj.resample(sol)
        obj.score_steps(problem.theta_init, sol, 5)
        out[alpha, use_target] = torch.cat(obj.initial_q_gradients(sol))
    torch.testing.assert_close(out[1.0, True], out[1.0, False])
    assert not torch.allclose(out[0.1, True], out[1.0, True])


def test_learned_q_gradient_settings_have_one_path_on_kw(tmp_path):
    """On kw the networks' settings are score.* only (score=learned_kw, Table 1's): a
    score.<key> override reaches both ScoreLearners, and the generic score=learned is refused
    with a line naming score=learned_kw."""
    from gac.errors import UserError
    from gac.settings.validation import validate_config

    cfg = _cfg("gac", "score=learned_kw")
    assert (cfg.score.hidden_dim, cfg.score.alpha_g, cfg.score.preset) == (256, 0.02, "kw")
    assert "hidden_dim" not in cfg.algo.kw.learned and "alpha_g" not in cfg.algo.kw.learned
    ws = KWWorkspace(_cfg("gac", *_learned(), "score.alpha_g=0.3", "score.hidden_dim=48"), tmp_path)
    objective = ws.estimator.objective
    for learner in (objective.expert_g, objective.learner_g):
        first = next(m for m in learner.q_gradient_net.modules() if isinstance(m, torch.nn.Linear))
        assert learner.alpha_g == 0.3 and first.out_features == 48
    with pytest.raises(UserError, match="score=learned_kw"):
        validate_config(_cfg("gac", "score=learned"))
