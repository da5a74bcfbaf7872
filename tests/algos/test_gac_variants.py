"""GAC's variants for a reward that re-teaches (issue 28): the reward step by SGD (it scales
with the Eq. 7 direction, Adam's does not), g_L at the demonstrations' starts, and SAC restarts
that leave the reward and the Q-gradients in place."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch.nn.utils import parameters_to_vector

from gac.algos.gac import GAC
from gac.errors import SettingError
from tests.conftest import SAC_SMALL, SCORE, random_replay
from tests.workspaces.imitation_demos import reach_demonstrations


def make_gac(**kwargs) -> GAC:
    return GAC([2], 1, reach_demonstrations(2), sac=SAC_SMALL, score=SCORE, seed=0, **kwargs)


def reward_vector(agent: GAC) -> torch.Tensor:
    return parameters_to_vector(agent.reward_net.parameters()).detach().clone()


def eq7_by_hand(agent: GAC) -> tuple:
    """After five Q-gradient updates on a replay batch: (batch, the agent's random draws before
    its next reward step, Eq. 7's direction drawn as that step draws it)."""
    from gac.algos.gac import EXPERT, LEARNER
    from gac.algos.imitation import policy_sample
    from gac.nn.losses import maxent_irl_direction

    batch = random_replay(64).sample(64, np.random.default_rng(0))
    for step in range(5):
        agent.update_models(batch, step)
    draws = (
        agent.sac.generator.get_state(),
        agent.generator.get_state(),
        agent.rng.bit_generator.state,
    )
    x0 = agent.learner_initial_obs()
    eq7 = maxent_irl_direction(
        agent.q_gradient(agent.expert_x0, agent.expert_a0, EXPERT),
        agent.q_gradient(x0, policy_sample(agent.sac, x0), LEARNER),
    )
    return batch, draws, eq7


def restore_draws(agent: GAC, draws: tuple) -> None:
    """Put the agent's generators back to `draws` (from `eq7_by_hand`)."""
    agent.sac.generator.set_state(draws[0])
    agent.generator.set_state(draws[1])
    agent.rng.bit_generator.state = draws[2]


def step_of(agent: GAC, direction: torch.Tensor) -> torch.Tensor:
    """The change of theta by one `ascend_reward(direction)`, the agent left as it was."""
    before = reward_vector(agent)
    opt_state = agent.reward_opt.state_dict()
    agent.ascend_reward(direction)
    after = reward_vector(agent)
    torch.nn.utils.vector_to_parameters(before, agent.reward_net.parameters())
    agent.reward_opt.load_state_dict(opt_state)
    return after - before


def test_sgd_reward_step_is_lr_times_the_direction() -> None:
    agent = make_gac(reward_optimizer="sgd", reward_lr=1e-2)
    direction = torch.linspace(-1.0, 2.0, reward_vector(agent).numel())
    torch.testing.assert_close(step_of(agent, direction), 1e-2 * direction)


def test_sgd_step_shrinks_with_the_direction_and_adams_does_not() -> None:
    """Late in a run the Eq. 7 direction shrinks as the learner matches the expert: SGD's step
    shrinks with it, Adam's first step is ~lr per parameter whatever the direction's size."""
    direction = torch.linspace(-1.0, 2.0, reward_vector(make_gac()).numel())
    ratios = {}
    for optimizer in ("sgd", "adam"):
        agent = make_gac(reward_optimizer=optimizer, reward_lr=1e-3)
        big, small = step_of(agent, direction), step_of(agent, 0.01 * direction)
        ratios[optimizer] = float(small.norm() / big.norm())
    assert ratios["sgd"] == pytest.approx(0.01, rel=1e-4)
    assert ratios["adam"] == pytest.approx(1.0, rel=1e-3)


def test_learner_starts_at_the_demonstrations_first_states() -> None:
    agent = make_gac(learner_starts="demonstrations", initial_batch_size=16)
    agent.observe_reset(np.array([5.0, -5.0], np.float32))  # a learner start, not used
    x0 = agent.learner_initial_obs()
    expert_x0 = {tuple(row.tolist()) for row in agent.expert_x0}
    assert x0.shape == (16, 2) and all(tuple(row.tolist()) in expert_x0 for row in x0)
    default = make_gac(initial_batch_size=16)
    default.observe_reset(np.array([5.0, -5.0], np.float32))
    assert (default.learner_initial_obs() == torch.tensor([5.0, -5.0])).all()


def test_sac_restarts_fresh_while_reward_and_q_gradients_persist() -> None:
    agent = make_gac(sac_reset_every_steps=5, reward_update_until_step=12, reward_lr=1e-2)
    batch = random_replay(64).sample(64, np.random.default_rng(0))
    resets = [step for step in range(1, 20) if agent.resets_sac_at(step)]
    assert resets == [5, 10]  # none once the reward is frozen (step 12)
    for step in range(1, 5):
        agent.update(batch, step)
    sac, reward, g_psi = agent.sac, reward_vector(agent), agent.learners[0].state_dict()
    actor_before = parameters_to_vector(sac.actor.parameters()).detach().clone()
    agent.update(batch, 5)  # restarts SAC first, then the usual update
    assert agent.sac is not sac
    fresh = make_gac().sac  # a SAC built with the run's own seed
    new_actor = parameters_to_vector(agent.sac.actor.parameters()).detach()
    assert not torch.allclose(new_actor, actor_before)
    assert not torch.allclose(new_actor, parameters_to_vector(fresh.actor.parameters()))
    assert agent.sac.reward_fn == agent.policy_reward  # SAC still maximises r_theta
    assert agent.sac.alpha.item() == pytest.approx(0.1, rel=1e-3)  # one alpha step from the start
    # the reward moved on (its step at 5 ran after the restart), g_psi kept its weights
    assert not torch.allclose(reward_vector(agent), reward)
    assert agent.learners[0].state_dict().keys() == g_psi.keys()


def test_a_restarted_agent_round_trips_through_its_state() -> None:
    agent = make_gac(sac_reset_every_steps=3)
    batch = random_replay(64).sample(64, np.random.default_rng(0))
    for step in range(1, 5):
        agent.update(batch, step)
    clone = make_gac(sac_reset_every_steps=3)
    clone.load_state_dict(agent.state_dict())
    obs = np.array([0.3, -0.2], np.float32)
    np.testing.assert_array_equal(agent.act(obs, True), clone.act(obs, True))


def test_with_an_empty_replay_the_restart_comes_before_acting_not_in_update() -> None:
    agent = make_gac(sac_reset_every_steps=5, sac_reset_clears_replay=True)
    batch = random_replay(64).sample(64, np.random.default_rng(0))
    assert [s for s in range(1, 12) if agent.restart_point(s) is True] == [5, 10]
    sac = agent.sac
    agent.update(batch, 15)  # a reset step: update leaves SAC alone (restart_point restarts it)
    assert agent.sac is sac
    assert agent.restart_point(15) and agent.sac is not sac
    kept = make_gac(sac_reset_every_steps=5)  # the replay kept: update restarts, no restart point
    assert not kept.restart_point(5)
    sac = kept.sac
    kept.update(batch, 5)
    assert kept.sac is not sac


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"reward_optimizer": "rmsprop"}, "reward_optimizer"),
        ({"sac_reset_clears_replay": True}, "needs sac_reset_every_steps"),
        ({"sac_reset_every_steps": 0}, "sac_reset_every_steps"),
        ({"learner_starts": "replay"}, "learner_starts"),
    ],
)
def test_bad_variant_settings_are_refused(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make_gac(**kwargs)


def test_a_state_only_reward_learns_and_saves_as_one(tmp_path) -> None:
    """`reward_state_only`: r_theta(x) with dim theta of the state's MLP, stepped by Eq. 7 like
    r_theta(x, a), written to reward.pt with its flag and re-read as the same function."""
    from gac.algos.reward_file import load_reward_file

    agent = make_gac(reward_state_only=True, initial_batch_size=8)
    full = make_gac(initial_batch_size=8)
    assert agent.reward_net.state_only and not full.reward_net.state_only
    hidden = agent.reward_kwargs["hidden_dim"]
    assert reward_vector(full).numel() - reward_vector(agent).numel() == hidden  # 1 action input
    assert agent.learners[0].param_dim == reward_vector(agent).numel()
    before = reward_vector(agent)
    for step in range(1, 4):
        agent.update(
            random_replay(64, seed=step).sample(32, np.random.default_rng(step)), 20 * step
        )
    assert not torch.equal(before, reward_vector(agent))
    loaded = load_reward_file(agent.save_reward(tmp_path / "reward.pt"))
    assert loaded.state_only
    obs, action = torch.randn(5, 2), torch.rand(5, 1)
    torch.testing.assert_close(loaded(obs, action), agent.reward_net(obs, action))
    torch.testing.assert_close(loaded(obs, action), loaded(obs, -action))
    assert "state_only" not in full.reward_kwargs  # the authors' files are unchanged


def test_past_learner_negatives_add_lambda_over_one_minus_gamma_times_demos_minus_replay() -> None:
    """past_learner_weight (issue 39): the reward step's direction is Eq. 7's plus
    lambda / (1 - gamma) (mean grad r on demonstrations - mean grad r on the replay batch),
    reproduced by hand with the same random draws (SGD, so theta moves by lr x direction)."""
    from gac.score.reward_grad import per_sample_reward_grad

    weight, lr = 0.5, 1e-2
    agent = make_gac(past_learner_weight=weight, reward_optimizer="sgd", reward_lr=lr)
    plain = make_gac(reward_optimizer="sgd", reward_lr=lr)
    batch, draws, eq7 = eq7_by_hand(agent)
    demos = agent.sample_expert(64)
    past = per_sample_reward_grad(agent.reward_net, demos.obs, demos.action).mean(0) - (
        per_sample_reward_grad(agent.reward_net, batch.obs, batch.action).mean(0)
    )
    expected = eq7 + weight / (1 - SCORE["discount"]) * past
    restore_draws(agent, draws)
    before = reward_vector(agent)
    metrics = agent.update_reward(batch, 20)
    torch.testing.assert_close(reward_vector(agent) - before, lr * expected, rtol=1e-4, atol=1e-7)
    assert metrics["train/past_learner_step_norm"] == pytest.approx(
        float((weight / (1 - SCORE["discount"]) * past).norm()), rel=1e-4
    )
    assert "train/past_learner_step_norm" not in plain.update_reward(batch, 20)
    with pytest.raises(SettingError, match="past_learner_weight must be >= 0"):
        make_gac(past_learner_weight=-1.0)
    with pytest.raises(SettingError, match="sac_reset_clears_replay empties"):
        make_gac(past_learner_weight=1.0, sac_reset_every_steps=100, sac_reset_clears_replay=True)


def test_gradient_penalty_descends_lambda_over_one_minus_gamma_times_the_wgan_gp_gradient() -> None:
    """reward_gradient_penalty (issue 39): the reward step's direction is Eq. 7's minus
    lambda_gp / (1 - gamma) grad_theta mean (||grad_(x, a) logit r|| - 1)^2 at
    demonstration-replay interpolates, reproduced by hand with the same draws (SGD)."""
    weight, lr = 0.3, 1e-2
    agent = make_gac(reward_gradient_penalty=weight, reward_optimizer="sgd", reward_lr=lr)
    batch, draws, eq7 = eq7_by_hand(agent)
    demos = agent.sample_expert(64)
    eps = torch.rand(64, 1, generator=agent.generator)
    net = agent.reward_net
    mixed = eps * torch.cat([demos.obs, demos.action], -1) + (1 - eps) * torch.cat(
        [batch.obs, batch.action], -1
    )
    mixed.requires_grad_(True)
    logit = net.net[:-1](mixed)  # the reward before its sigmoid
    (slope,) = torch.autograd.grad(logit.sum(), mixed, create_graph=True)
    penalty = ((slope.norm(dim=-1) - 1) ** 2).mean()
    grads = torch.autograd.grad(penalty, list(net.parameters()), allow_unused=True)
    assert grads[-1] is None  # the output bias moves no slope
    grad = torch.cat([g.reshape(-1) for g in grads[:-1]] + [torch.zeros(1)])
    expected = eq7 - weight / (1 - SCORE["discount"]) * grad
    restore_draws(agent, draws)
    before = reward_vector(agent)
    metrics = agent.update_reward(batch, 20)
    torch.testing.assert_close(reward_vector(agent) - before, lr * expected, rtol=1e-4, atol=1e-7)
    assert metrics["train/gradient_penalty"] == pytest.approx(float(penalty.detach()), rel=1e-5)
    assert "train/gradient_penalty" not in make_gac().update_reward(batch, 20)
    with pytest.raises(SettingError, match="reward_gradient_penalty must be >= 0"):
        make_gac(reward_gradient_penalty=-1.0)


def test_the_penalty_generator_round_trips_through_the_agents_state() -> None:
    agent, other = make_gac(reward_gradient_penalty=1.0), make_gac()
    torch.rand(3, generator=agent.generator)  # move it off its seed
    other.load_state_dict(agent.state_dict())
    assert torch.equal(
        torch.rand(4, generator=other.generator), torch.rand(4, generator=agent.generator)
    )
