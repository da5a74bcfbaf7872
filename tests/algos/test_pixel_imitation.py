"""The learned-reward agents and BC from pixels: random-shift augmentation against a crop by
hand, the reward head on detached target-encoder features (dim theta, no gradient into the
encoder, the raw-pixel reward module and its file), and every algorithm through the real
configs on cartpole_swingup_pixels at a tiny budget."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from gac.algos.airl import AIRL
from gac.algos.bc import BC
from gac.algos.dac import DAC
from gac.algos.encoded_reward import EncodedReward
from gac.algos.gac import GAC
from gac.algos.gcl import GCL
from gac.algos.reward_file import load_reward_file
from gac.algos.sac import SAC
from gac.data.batches import TransitionBatch
from gac.data.demos import save_demonstrations
from gac.nn.augment import random_shift
from gac.score.reward_grad import num_params
from gac.workspace import make_workspace
from tests.conftest import SCORE, compose_train, pixel_demos

OBS = (6, 32, 32)  # two stacked 32x32 RGB frames: the encoder's convs at a test's size
SAC_PIXELS = {"hidden_dim": 32, "hidden_depth": 1, "augment_pad": 4}


def pixel_batch(n: int = 16, seed: int = 1) -> TransitionBatch:
    gen = torch.Generator().manual_seed(seed)
    obs = torch.randint(0, 256, (2 * n, *OBS), generator=gen).float()
    return TransitionBatch(
        obs=obs[:n],
        action=torch.rand(n, 1, generator=gen) * 2 - 1,
        reward=torch.zeros(n, 1),
        next_obs=obs[n:],
        discount=torch.ones(n, 1),
    )


def _vector(module: torch.nn.Module) -> torch.Tensor:
    return torch.nn.utils.parameters_to_vector(module.parameters()).detach().clone()


# ----- augmentation ---------------------------------------------------------------------------
def test_random_shift_is_a_crop_of_the_border_replicated_image() -> None:
    gen = torch.Generator().manual_seed(0)
    images = torch.randint(0, 256, (5, 3, 10, 12), generator=gen, dtype=torch.uint8)
    offsets = torch.tensor([[0, 0], [4, 4], [8, 8], [1, 7], [6, 2]])
    shifted = random_shift(images, 4, offsets=offsets)
    assert shifted.shape == images.shape and shifted.dtype == torch.uint8
    padded = F.pad(images.float(), (4, 4, 4, 4), mode="replicate")
    for k, (dy, dx) in enumerate(offsets.tolist()):
        expected = padded[k, :, dy : dy + 10, dx : dx + 12].to(torch.uint8)
        assert torch.equal(shifted[k], expected)
    assert torch.equal(shifted[1], images[1])  # offset (pad, pad): no shift
    assert torch.equal(shifted[0, :, 4:, 4:], images[0, :, :6, :8])  # shift down-right by 4
    assert random_shift(images, 0) is images
    drawn = random_shift(images, 2, torch.Generator().manual_seed(3))
    again = random_shift(images, 2, torch.Generator().manual_seed(3))
    assert torch.equal(drawn, again) and not torch.equal(drawn, images)
    with pytest.raises(ValueError, match=r"\[B, C, H, W\]"):
        random_shift(images[0], 4)


def test_sac_shifts_pixel_batches_and_refuses_a_pad_on_states() -> None:
    agent = SAC(OBS, 1, hidden_dim=32, hidden_depth=1, augment_pad=4, seed=0)
    batch = pixel_batch()
    shifted = agent.augment(batch)
    assert not torch.equal(shifted.obs, batch.obs) and not torch.equal(
        shifted.next_obs, batch.next_obs
    )
    assert torch.equal(shifted.action, batch.action)
    agent.update(batch, 0)  # trains on the shifted batch
    assert SAC(OBS, 1, hidden_dim=32, hidden_depth=1).augment(batch) is batch
    with pytest.raises(ValueError, match="augment_pad must be 0, or > 0 for pixel"):
        SAC([3], 1, augment_pad=4)


# ----- the reward head on encoder features ----------------------------------------------------
def _agent(cls, **kwargs):
    extra = {"score": SCORE} if cls is GAC else {}
    return cls(list(OBS), 1, pixel_demos(), sac=SAC_PIXELS, **extra, **kwargs)


@pytest.mark.parametrize("cls", [DAC, AIRL, GCL, GAC])
def test_reward_steps_train_the_head_not_the_encoder(cls) -> None:
    agent = _agent(cls, reward_update_every_steps=1)
    feature_dim = agent.sac.encoder.feature_dim
    assert agent.feature_dim == feature_dim == 50
    assert num_params(agent.reward_net) == (feature_dim + 1) * 64 + 64 + 64 + 1  # a small theta
    encoder, target, reward = (
        _vector(agent.sac.encoder),
        _vector(agent.sac.encoder_target),
        _vector(agent.reward_net),
    )
    batch = pixel_batch()
    for step in range(3):
        agent.update_models(batch, step)
        agent.update_reward(batch, step)
    assert not torch.equal(_vector(agent.reward_net), reward)
    assert torch.equal(_vector(agent.sac.encoder), encoder)  # no reward gradient reaches it
    assert torch.equal(_vector(agent.sac.encoder_target), target)
    agent.update(batch, 3)  # the full step: SAC's critic now trains the encoder
    assert not torch.equal(_vector(agent.sac.encoder), encoder)


def test_learned_reward_reads_raw_pixels_and_its_file_rebuilds_it(tmp_path: Path) -> None:
    agent = _agent(GCL)
    batch = pixel_batch()
    module = agent.learned_reward()
    assert isinstance(module, EncodedReward)
    with torch.no_grad():
        expected = agent.reward_net(agent.sac.encoder_target(batch.obs), batch.action)
        torch.testing.assert_close(module(batch.obs, batch.action), expected)
        torch.testing.assert_close(agent.policy_reward(batch.obs, batch.action, batch.next_obs),
                                   expected.unsqueeze(-1))  # fmt: skip
    path = agent.save_reward(tmp_path / "reward.pt")
    rebuilt = load_reward_file(path)
    assert isinstance(rebuilt, EncodedReward)
    with torch.no_grad():
        torch.testing.assert_close(rebuilt(batch.obs, batch.action), expected)


def test_augmented_features_differ_and_plain_ones_are_deterministic() -> None:
    agent = _agent(DAC)
    obs = pixel_batch().obs
    plain = agent.features(obs)
    assert plain.shape == (16, 50) and not plain.requires_grad
    torch.testing.assert_close(agent.features(obs), plain)
    assert not torch.allclose(agent.features(obs, augment=True), plain)


def test_gac_from_pixels_keeps_uint8_episode_starts_and_checks_its_q_gradients() -> None:
    agent = _agent(GAC)
    frame = np.full(OBS, 7, np.uint8)
    agent.observe_reset(frame)
    assert agent.initial_obs.dtype == np.uint8 and agent.initial_obs.shape[1:] == OBS
    batch = pixel_batch()
    agent.update(batch, 0)
    other = _agent(GAC)
    other.load_state_dict(agent.state_dict())
    assert np.array_equal(other.initial_obs[0], frame)
    rollouts = [(pixel_batch(8, seed).obs, pixel_batch(8, seed).action) for seed in (2, 3)]
    check = agent.check_q_gradients(rollouts)
    assert all(np.isfinite(v) for v in check.values())


def test_bc_from_pixels_trains_encoder_and_actor_on_shifted_demonstrations() -> None:
    agent = BC(list(OBS), 1, pixel_demos(), hidden_dim=32, hidden_depth=1, augment_pad=4)
    encoder = _vector(agent.encoder)
    losses = [agent.update(pixel_batch(), step)["train/bc_loss"] for step in range(30)]
    assert np.mean(losses[-5:]) < np.mean(losses[:5])
    assert not torch.equal(_vector(agent.encoder), encoder)
    assert agent.act(np.zeros(OBS, np.uint8), eval_mode=True).shape == (1,)
    other = BC(list(OBS), 1, pixel_demos(), hidden_dim=32, hidden_depth=1, augment_pad=4)
    other.load_state_dict(agent.state_dict())
    torch.testing.assert_close(_vector(other.encoder), _vector(agent.encoder))
    with pytest.raises(ValueError, match="augment_pad"):
        BC([2], 1, pixel_demos(obs_shape=(2,)), augment_pad=4)


# ----- through the real configs -----------------------------------------------------------------
@pytest.mark.integration  # pixel trainings: a rendered episode per evaluation
@pytest.mark.parametrize("algo", ["bc", "dac", "airl", "gcl", "gac"])
def test_each_algorithm_trains_from_pixels_through_the_configs(algo: str, tmp_path: Path) -> None:
    demos = pixel_demos(30, (9, 32, 32), "cartpole_swingup_pixels")
    path = save_demonstrations(tmp_path / "demos.pt", demos)
    cfg = compose_train(
        ["env=cartpole_swingup_pixels", f"algo={algo}", "experiment=smoke", f"demos={path}"]
        + ["env.image_size=32", "num_steps=24", "rl.seed_steps=12", "rl.batch_size=8"]
        + ["rl.eval_every_steps=24", "rl.num_eval_episodes=1", "rl.num_final_eval_episodes=1"]
    )
    assert cfg.algo.dmc.get("sac", cfg.algo.dmc).augment_pad == 4  # the pixel env's pad
    ws = make_workspace(cfg, tmp_path / "run")
    untrained = make_workspace(cfg, tmp_path / "untrained").agent  # the same seed's start
    metrics = ws.train()
    assert metrics["status"] == "finished" and np.isfinite(metrics["eval/episode_reward"])
    # training moved the policy (BC's own, else SAC's actor)
    policy = (lambda agent: agent.actor) if algo == "bc" else (lambda agent: agent.sac.actor)
    assert not torch.equal(_vector(policy(ws.agent)), _vector(policy(untrained)))
    if algo != "bc":
        assert isinstance(load_reward_file(tmp_path / "run" / "reward.pt"), EncodedReward)
        assert -1.0 <= metrics["eval/reward_corr_replay"] <= 1.0  # a correlation, not NaN


@pytest.mark.parametrize("experiment", ["fig2_paper", "fig2_cpu"])
def test_figure2_protocols_sweep_demo_counts_on_pixel_tasks(experiment: str) -> None:
    from hydra import compose, initialize_config_dir

    from tests.conftest import CONF_DIR

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose(
            "train", [f"experiment={experiment}", "env=cartpole_swingup_pixels", "algo=gac"],
            return_hydra_config=True,
        )  # fmt: skip
    params = cfg.hydra.sweeper.params
    assert params.num_demos == "1,5,10" and params.algo == "bc,dac,airl,gcl,gac"
    assert all(env.endswith("_pixels") for env in params.env.split(","))
    assert cfg.demos == "outputs/demos/cartpole_swingup_pixels_10.pt"  # gac-demos expert=...'s
    assert cfg.env.from_pixels and cfg.algo.dmc.sac.augment_pad == 4
    assert cfg.rl.num_final_eval_episodes == 20
