"""GAC (Algorithm 3): closed-form reward Jacobian at DMC sizes, Q-gradient losses falling on a
fixed batch (one indicator network or two), the Eq. 7 reward step, episode starts, errors, and
a learned reward that ranks expert actions above random ones on the mock reach task."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import torch

from gac.algos.gac import EXPERT, GAC, LEARNER, episode_starts
from gac.algos.imitation import policy_sample
from gac.nn.losses import maxent_irl_direction
from gac.score.networks import RewardMLP
from gac.score.reward_grad import func_per_sample_grad, num_params, per_sample_reward_grad
from tests.conftest import SAC_SMALL, SCORE, random_replay
from tests.workspaces.imitation_demos import reach_demonstrations


def test_reward_jacobian_at_cartpole_size_equals_autograd() -> None:
    """The paper's reward ([x, a] -> 64 -> 1, sigmoid) on cartpole (D=5, A=1): P = 513."""
    torch.manual_seed(0)
    net = RewardMLP(5, 1, hidden_dim=64)
    assert num_params(net) == 513
    obs, action = torch.randn(16, 5), torch.rand(16, 1) * 2 - 1
    closed = per_sample_reward_grad(net, obs, action)  # auto -> closed form
    rows = []
    for b in range(16):
        grads = torch.autograd.grad(net(obs[b : b + 1], action[b : b + 1]).sum(), net.parameters())
        rows.append(torch.cat([g.flatten() for g in grads]))
    torch.testing.assert_close(closed, torch.stack(rows), rtol=1e-5, atol=1e-7)
    torch.testing.assert_close(closed, func_per_sample_grad(net, obs, action), rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("num_indicators", [2, 0])
def test_q_gradient_losses_fall_on_a_fixed_batch(num_indicators: int) -> None:
    agent = GAC(
        [2],
        1,
        reach_demonstrations(2),
        sac=SAC_SMALL,
        score={**SCORE, "num_indicators": num_indicators},
    )
    assert len(agent.learners) == (1 if num_indicators else 2)
    batch = random_replay(64).sample(64, np.random.default_rng(0))
    agent.rng = np.random.default_rng(0)
    first = agent.update_models(batch, 1)
    for step in range(2, 150):
        agent.rng = np.random.default_rng(0)  # the same expert batch each time
        last = agent.update_models(batch, step)
    keys = [k for k in first if k.endswith("q_gradient_loss")]
    assert len(keys) == (1 if num_indicators else 2)
    for k in keys:
        assert math.isfinite(last[k]) and last[k] < 0.5 * first[k], k
    g = agent.q_gradient(batch.obs, batch.action, EXPERT)
    assert g.shape == (64, num_params(agent.reward_net)) and torch.isfinite(g).all()


def test_reward_step_ascends_eq7_at_initial_state_actions() -> None:
    demos = reach_demonstrations(2)
    agent = GAC([2], 1, demos, sac=SAC_SMALL, score=SCORE, reward_lr=1e-2, initial_batch_size=8)
    batch = random_replay(64).sample(64, np.random.default_rng(0))
    for step in range(20):
        agent.update_models(batch, step)
    starts = episode_starts(demos.episode_lengths)
    assert starts.tolist() == [0, 50]
    # the direction by hand, with the generators the agent will use
    sac_gen, rng = agent.sac.generator.get_state(), copy.deepcopy(agent.rng.bit_generator.state)
    x0 = agent.learner_initial_obs()  # no learner episode start seen yet: the expert's x0
    assert all(any(torch.equal(x, demos.obs[s]) for s in starts) for x in x0)
    a0 = policy_sample(agent.sac, x0)
    direction = maxent_irl_direction(
        agent.q_gradient(demos.obs[starts], demos.action[starts], EXPERT),
        agent.q_gradient(x0, a0, LEARNER),
    )
    agent.sac.generator.set_state(sac_gen)
    agent.rng.bit_generator.state = rng
    before = torch.nn.utils.parameters_to_vector(agent.reward_net.parameters()).detach().clone()
    metrics = agent.update_reward(batch, 20)
    after = torch.nn.utils.parameters_to_vector(agent.reward_net.parameters()).detach()
    assert metrics["train/reward_step_norm"] == pytest.approx(direction.norm().item(), rel=1e-5)
    moved = direction.abs() > 1e-4  # (Adam's eps matters below)
    torch.testing.assert_close(
        (after - before)[moved], 1e-2 * direction.sign()[moved], rtol=1e-3, atol=1e-6
    )


def test_demonstration_states_variant_pairs_expert_and_learner_at_the_same_states() -> None:
    demos = reach_demonstrations(2)
    agent = GAC(
        [2], 1, demos, sac=SAC_SMALL, score=SCORE, reward_states="demonstrations",
        initial_batch_size=16,
    )  # fmt: skip
    seen = []
    original = agent.q_gradient
    agent.q_gradient = lambda x, a, who: seen.append((x, who)) or original(x, a, who)  # type: ignore
    metrics = agent.update_reward(random_replay(8).sample(8, np.random.default_rng(0)), 0)
    (x_expert, who_e), (x_learner, who_l) = seen
    assert (who_e, who_l) == (EXPERT, LEARNER) and x_expert.shape == (16, 2)
    torch.testing.assert_close(x_expert, x_learner)  # the same demonstration states
    assert all(any(torch.equal(x, d) for d in demos.obs) for x in x_expert)
    assert math.isfinite(metrics["train/reward_step_norm"])
    with pytest.raises(ValueError, match="reward_states must be"):
        GAC([2], 1, demos, sac=SAC_SMALL, score=SCORE, reward_states="all")


def test_learner_episode_starts_come_from_observe_reset_and_feed_the_reward_step() -> None:
    agent = GAC([2], 1, reach_demonstrations(1), sac=SAC_SMALL, score=SCORE, initial_batch_size=64)
    batch = random_replay(32).sample(32, np.random.default_rng(0))
    for step in range(0, 120):
        obs = np.array([step / 100.0, 0.0], np.float32)
        if step % 50 == 0:
            agent.observe_reset(obs)
        agent.act(obs, eval_mode=False)
        agent.sac.update = lambda b, s: {}  # type: ignore[method-assign]  (speed)
        agent.update(batch, step)
    assert agent.num_initial == 3
    np.testing.assert_allclose(agent.initial_obs[:3, 0], [0.0, 0.5, 1.0])
    x0 = agent.learner_initial_obs()  # the reward step's x0~ are drawn from those three
    assert x0.shape == (64, 2) and set(x0[:, 0].tolist()) <= {0.0, 0.5, 1.0}
    state = copy.deepcopy(agent.state_dict())
    other = GAC([2], 1, reach_demonstrations(1), sac=SAC_SMALL, score=SCORE, seed=3)
    other.load_state_dict(state)
    assert other.num_initial == 3
    x = torch.randn(4, 2), torch.rand(4, 1)
    torch.testing.assert_close(other.q_gradient(*x, LEARNER), agent.q_gradient(*x, LEARNER))


def test_gac_errors_name_the_problem() -> None:
    demos = reach_demonstrations(1)
    with pytest.raises(ValueError, match="needs score=learned"):
        GAC([2], 1, demos, sac=SAC_SMALL, score={"name": "exact", "method": "solve"})
    with pytest.raises(ValueError, match="num_indicators must be 0"):
        GAC([2], 1, demos, sac=SAC_SMALL, score={**SCORE, "num_indicators": 3})
    with pytest.raises(ValueError, match="q_update_every_steps must be >= 1"):
        GAC([2], 1, demos, sac=SAC_SMALL, score={**SCORE, "q_update_every_steps": 0})


def test_q_update_every_steps_runs_eq4_at_every_kth_env_step_and_every_warmup_update() -> None:
    """score.q_update_every_steps = 3 with 2 warm-up updates: Eq. 4 at the two warm-up
    updates, then only at env steps 3, 6, 9 of 2..10; between them the last metrics repeat
    and the reward and SAC steps still run at every step."""
    score = {**SCORE, "q_update_every_steps": 3}
    agent = GAC([2], 1, reach_demonstrations(1), sac=SAC_SMALL, score=score, warmup_updates=2)
    batch = random_replay(64).sample(64, np.random.default_rng(0))
    learner = agent.learners[0]
    counts, sac_steps = [], []
    for step in range(0, 11):
        metrics = agent.update(batch, step)
        counts.append(learner.num_q_updates)
        sac_steps.append("train/critic_loss" in metrics)
    assert counts == [1, 2, 2, 3, 3, 3, 4, 4, 4, 5, 5]
    assert sac_steps == [False, False] + [True] * 9
    assert "train/q_gradient_loss" in agent.update(batch, 11)  # repeated from step 9


def test_the_score_groups_values_build_the_q_gradient_networks() -> None:
    score = {**SCORE, "hidden_dim": 16, "num_indicators": 0}
    agent = GAC([2], 1, reach_demonstrations(1), sac=SAC_SMALL, score=score)
    assert agent.score_cfg["hidden_dim"] == 16 and agent.score_cfg["alpha_g"] == SCORE["alpha_g"]
    assert len(agent.learners) == 2  # num_indicators 0: two networks
    assert agent.learners[0].q_gradient_net.net[0].out_features == 16


def test_learner_rows_are_the_first_rows_of_the_replay_batch() -> None:
    """score.batch_size = 16 of a 64-row SAC batch: g_L's Eq. 4 step sees exactly those rows."""
    score = {**SCORE, "batch_size": 16, "num_indicators": 0}
    agent = GAC([2], 1, reach_demonstrations(1), sac=SAC_SMALL, score=score, seed=0)
    batch = random_replay(128).sample(64, np.random.default_rng(0))
    seen = []
    learner = agent.learners[LEARNER]
    original = learner.update_q_gradient
    learner.update_q_gradient = lambda part, *a, **k: seen.append(part) or original(part, *a, **k)
    agent.update_q_gradients(batch)
    assert seen[0].obs.shape[0] == 16
    torch.testing.assert_close(seen[0].obs, batch.obs[:16])


def test_gac_reward_ranks_expert_actions_above_random_ones() -> None:
    """Measure: on 250 states of 5 fresh expert episodes, the fraction of states where
    r(x, a_expert) > r(x, a_random), a_random ~ U[-1, 1]; 0.5 is chance. Threshold 0.7
    after 400 GAC iterations (every one a reward step, lr 1e-3) on a fixed random replay."""
    agent = GAC([2], 1, reach_demonstrations(2), sac=SAC_SMALL, score=SCORE, reward_lr=1e-3, seed=0)
    replay, rng = random_replay(512), np.random.default_rng(1)
    for step in range(400):
        metrics = agent.update(replay.sample(64, rng), step)
    assert all(math.isfinite(v) for v in metrics.values())
    test = reach_demonstrations(5, seed=7)
    with torch.no_grad():
        r_expert = agent.reward_net(test.obs, test.action)
        random_action = torch.rand(test.action.shape, generator=torch.Generator().manual_seed(0))
        r_random = agent.reward_net(test.obs, random_action * 2 - 1)
    ranking = (r_expert > r_random).float().mean().item()
    assert ranking > 0.7, ranking
