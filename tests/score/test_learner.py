"""Component layer: ScoreLearner updates, expectations, determinism, save/load, Algorithm 2 loop."""

import numpy as np
import pytest
import torch

from gac.data.batches import TransitionBatch
from gac.data.replay import ReplayBuffer
from gac.run.checkpoint import load_checkpoint, save_checkpoint
from gac.score import DiscreteActionDist, RewardMLP, ScoreLearner, num_params, score_learning
from gac.score.reward_grad import per_sample_reward_grad

OBS, ACT = 3, 2


def make_batch(batch: int = 16, seed: int = 0, next_action: bool = True) -> TransitionBatch:
    gen = torch.Generator().manual_seed(seed)
    return TransitionBatch(
        obs=torch.randn(batch, OBS, generator=gen),
        action=torch.randn(batch, ACT, generator=gen),
        reward=torch.zeros(batch, 1),
        next_obs=torch.randn(batch, OBS, generator=gen),
        discount=torch.ones(batch, 1),
        next_action=torch.randn(batch, ACT, generator=gen) if next_action else None,
    )


def make_learner(param_dim: int, seed: int = 0, gamma: float = 0.9, **kw) -> ScoreLearner:
    kw = {"hidden_dim": 32, "hidden_depth": 2, "lr_q_gradient": 1e-3, "lr_score": 1e-3} | kw
    return ScoreLearner(OBS, ACT, param_dim, gamma, seed=seed, **kw)


def randomize_output(learner: ScoreLearner) -> None:
    """Undo the zero init of g_psi's last layer so the outputs below are not trivially 0."""
    with torch.random.fork_rng():
        torch.manual_seed(123)
        torch.nn.init.normal_(learner.q_gradient_net.net[-1].weight)
        torch.nn.init.normal_(learner.q_gradient_net.net[-1].bias)


def test_q_gradient_regression_with_zero_discount_fits_reward_grad() -> None:
    """gamma = 0: Eq. 4's fixed point is g(x, a) = grad r(x, a); 1500 steps fit it within 5%."""
    torch.manual_seed(0)
    reward = RewardMLP(OBS, ACT, 4, 1)
    batch = make_batch(32)
    reward_grad = per_sample_reward_grad(reward, batch.obs, batch.action)
    learner = make_learner(num_params(reward), gamma=0.0)
    first = learner.update_q_gradient(batch, batch.next_action, reward_grad)
    for _ in range(1500):
        last = learner.update_q_gradient(batch, batch.next_action, reward_grad)
    assert last["train/q_gradient_loss"] < 0.01 * first["train/q_gradient_loss"]
    err = (learner.q_gradient(batch.obs, batch.action) - reward_grad).norm() / reward_grad.norm()
    assert err < 0.05


def test_expected_next_action_equals_average_of_network_outputs() -> None:
    learner = make_learner(5, num_indicators=2)
    randomize_output(learner)
    obs = torch.randn(4, OBS)
    actions = torch.randn(3, ACT)
    probs = torch.softmax(torch.randn(4, 3), dim=1)
    got = learner.q_gradient(obs, DiscreteActionDist(actions, probs), indicator=1)
    manual = sum(
        probs[:, k : k + 1] * learner.q_gradient(obs, actions[k].expand(4, ACT), indicator=1)
        for k in range(3)
    )
    assert got.abs().max() > 0.1
    torch.testing.assert_close(got, manual)


def test_target_moves_by_alpha_g() -> None:
    learner = make_learner(5, alpha_g=0.1)
    before = [p.clone() for p in learner.q_gradient_target.parameters()]
    learner.update_q_gradient(make_batch(), make_batch().next_action, torch.randn(16, 5))
    for b, t, s in zip(
        before,
        learner.q_gradient_target.parameters(),
        learner.q_gradient_net.parameters(),
        strict=True,
    ):
        torch.testing.assert_close(t, 0.9 * b + 0.1 * s)
        assert not t.requires_grad


def test_score_update_lowers_eq5_loss() -> None:
    learner = make_learner(5)
    randomize_output(learner)
    obs, action = torch.randn(32, OBS), torch.randn(32, ACT)
    contrast = DiscreteActionDist(torch.eye(ACT), torch.full((32, ACT), 0.5))
    first = learner.update_score(obs, action, contrast)
    for _ in range(300):
        last = learner.update_score(obs, action, contrast)
    assert last["train/score_loss"] < 0.05 * first["train/score_loss"]
    with pytest.raises(ValueError, match="no score network"):
        make_learner(5, use_score_net=False).update_score(obs, action, contrast)


def run_a_little(learner: ScoreLearner, reward: RewardMLP, seed: int) -> dict[str, float]:
    seeds = iter(range(seed, seed + 1000))
    return score_learning(
        reward,
        learner,
        lambda: make_batch(seed=next(seeds)),
        num_steps=5,
        num_q_updates=2,
        policy=lambda obs: torch.tanh(obs[:, :ACT]),
    )


def test_same_seed_same_metrics_and_save_load_round_trip(tmp_path) -> None:
    torch.manual_seed(0)
    reward = RewardMLP(OBS, ACT, 4, 1)
    a, b = make_learner(num_params(reward), seed=7), make_learner(num_params(reward), seed=7)
    assert run_a_little(a, reward, 0) == run_a_little(b, reward, 0)
    save_checkpoint(tmp_path / "score.pt", {"score_learner": a.state_dict()})
    c = make_learner(num_params(reward), seed=99)
    c.load_state_dict(load_checkpoint(tmp_path / "score.pt")["score_learner"])
    assert c.num_q_updates == 10 and c.num_score_updates == 5
    obs, action = torch.randn(4, OBS), torch.randn(4, ACT)
    torch.testing.assert_close(c.q_gradient(obs, action), a.q_gradient(obs, action))
    torch.testing.assert_close(c.score(obs, action), a.score(obs, action))
    assert run_a_little(c, reward, 50) == run_a_little(a, reward, 50)  # optimizer state restored
    with pytest.raises(ValueError, match="score network"):
        make_learner(num_params(reward), use_score_net=False).load_state_dict(a.state_dict())


def test_score_learning_loop_follows_algorithm_2() -> None:
    torch.manual_seed(0)
    reward = RewardMLP(OBS, ACT, 4, 1)
    learner = make_learner(num_params(reward))
    calls = {"rl": 0, "policy": 0}

    def rl_step() -> dict[str, float]:
        calls["rl"] += 1
        return {"train/actor_loss": 0.0}

    def policy(obs: torch.Tensor) -> torch.Tensor:
        calls["policy"] += 1
        return torch.zeros(obs.shape[0], ACT)

    metrics = score_learning(
        reward, learner, make_batch, num_steps=3, policy=policy, rl_step=rl_step, num_q_updates=4
    )
    assert calls == {"rl": 3, "policy": 3 * 4 + 3}  # N_psi next actions + 1 contrast per step
    assert learner.num_q_updates == 12 and learner.num_score_updates == 3
    assert {"train/q_gradient_loss", "train/score_loss", "train/actor_loss"} <= metrics.keys()
    # offline: no policy, next actions from the buffer, score network left alone
    offline = make_learner(num_params(reward))
    score_learning(reward, offline, make_batch, num_steps=2)
    assert offline.num_q_updates == 2 and offline.num_score_updates == 0
    with pytest.raises(ValueError, match="next_action"):
        score_learning(reward, offline, lambda: make_batch(next_action=False), num_steps=1)


def test_shared_network_with_indicator() -> None:
    """One g_psi for learner (0) and expert (1): score_learning(indicator=1) trains the expert
    slot (Eq. 4 and Eq. 5) toward its regression target, and a mixed-id batch returns each
    row's own Q-gradient."""
    torch.manual_seed(0)
    reward = RewardMLP(OBS, ACT, 4, 1)
    # gamma = 0: Eq. 4's target is grad r(x, a) itself, fixed, so the fit can be measured
    learner = make_learner(num_params(reward), gamma=0.0, num_indicators=2)
    obs, action = torch.randn(8, OBS), torch.randn(8, ACT)
    batch = make_batch()  # make_batch() is the same batch at every call
    target = per_sample_reward_grad(reward, batch.obs, batch.action)

    def error(indicator: int) -> float:
        got = learner.q_gradient(batch.obs, batch.action, indicator=indicator)
        return float((got - target).norm() / target.norm())

    assert error(1) == pytest.approx(1.0)  # zero-initialised output: g = 0
    metrics = score_learning(
        reward,
        learner,
        make_batch,
        num_steps=300,
        indicator=1,
        policy=lambda x: torch.zeros(x.shape[0], ACT),
    )
    assert error(1) < 0.1, error(1)
    # Eq. 4 loss at the last step vs. its value at g = 0 (the mean squared target)
    assert metrics["train/q_gradient_loss"] < 0.01 * float(target.pow(2).mean())
    # the fit is the expert slot's: the untrained learner slot (0) is much further off
    assert error(0) > 2 * error(1), (error(0), error(1))
    expert = learner.q_gradient(obs, action, indicator=1)
    both = learner.q_gradient(obs, action, indicator=torch.tensor([0, 1] * 4))
    torch.testing.assert_close(both[1::2], expert[1::2])
    assert learner.num_q_updates == 300 and learner.num_score_updates == 300


def test_score_learning_reads_the_shared_replay_buffer() -> None:
    """gac.data.ReplayBuffer batches (discount [B, 1], next_action None) work online."""
    rng = np.random.default_rng(0)
    replay = ReplayBuffer((OBS,), ACT, capacity=100)
    for _ in range(50):
        obs, next_obs = rng.normal(size=OBS), rng.normal(size=OBS)
        replay.add(obs, rng.uniform(-1, 1, ACT), 0.0, next_obs, float(rng.random() > 0.1))
    torch.manual_seed(0)
    reward = RewardMLP(OBS, ACT, 4, 1)
    learner = make_learner(num_params(reward))
    metrics = score_learning(
        reward,
        learner,
        lambda: replay.sample(16, rng),
        num_steps=3,
        policy=lambda x: torch.tanh(x[:, :ACT]),
    )
    assert np.isfinite(metrics["train/q_gradient_loss"]) and learner.num_q_updates == 3
    with pytest.raises(ValueError, match="next_action"):
        score_learning(reward, learner, lambda: replay.sample(16, rng), num_steps=1)


def test_bad_arguments_raise() -> None:
    with pytest.raises(ValueError, match="gamma"):
        make_learner(5, gamma=1.0)
    with pytest.raises(ValueError, match="alpha_g"):
        make_learner(5, alpha_g=0.0)
    learner = make_learner(5)
    batch = make_batch()
    with pytest.raises(ValueError, match="reward_grad"):
        learner.update_q_gradient(batch, batch.next_action, torch.zeros(16, 6))
    with pytest.raises(ValueError, match="discount"):
        learner.update_q_gradient(
            batch._replace(discount=torch.ones(3)), batch.next_action, torch.zeros(16, 5)
        )


def test_bfloat16_precision_keeps_float32_weights_and_outputs() -> None:
    """precision="bfloat16": the passes run in bf16 matmuls, but weights, optimizer state and
    the Q-gradients returned stay float32, within bf16 rounding of the float32 learner's."""
    exact, half = make_learner(5), make_learner(5, precision="bfloat16")
    for learner in (exact, half):
        randomize_output(learner)
    batch = make_batch()
    g32 = exact.q_gradient(batch.obs, batch.action)
    g16 = half.q_gradient(batch.obs, batch.action)
    assert g16.dtype == torch.float32
    assert not torch.equal(g16, g32)  # bf16 really ran
    assert torch.allclose(g16, g32, rtol=0.05, atol=0.05 * g32.abs().mean().item())
    metrics = half.update_q_gradient(batch, batch.next_action, torch.randn(16, 5))
    assert np.isfinite(metrics["train/q_gradient_loss"])
    assert all(p.dtype == torch.float32 for p in half.q_gradient_net.parameters())
    state = half.q_gradient_opt.state_dict()["state"]
    assert all(v["exp_avg"].dtype == torch.float32 for v in state.values())
    with pytest.raises(ValueError, match="precision"):
        make_learner(5, precision="float16")
