"""device=cuda for every learned component (marked gpu: run with `pytest -m gpu` on a machine
with CUDA; skipped elsewhere). The same updates as on the CPU, on CUDA tensors."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from gac.algos.reward_file import load_reward_file
from gac.run.checkpoint import load_checkpoint
from gac.run.run_dir import REWARD_FILE
from gac.workspace import make_workspace
from tests.conftest import compose_train, pixel_demos
from tests.workspaces.imitation_demos import save_reach_demonstrations

pytestmark = [
    pytest.mark.gpu,
    pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device"),
]


def test_replay_batches_arrive_on_the_device() -> None:
    from gac.data.replay import ReplayBuffer

    replay = ReplayBuffer((3, 8, 8), 2, 100, obs_dtype=np.uint8)
    for _ in range(10):
        replay.add(
            np.zeros((3, 8, 8), np.uint8),
            np.zeros(2, np.float32),
            1.0,
            np.ones((3, 8, 8), np.uint8),
            1.0,
        )
    batch = replay.sample(4, np.random.default_rng(0), "cuda")
    assert batch.obs.is_cuda and batch.obs.dtype == torch.float32 and batch.reward.is_cuda


def _check_what_the_run_wrote(run, algo: str, final: dict) -> None:
    """The final checkpoint is at the budget's step; a learned-reward run's reward.pt loads."""
    assert load_checkpoint(run / "checkpoints" / "final.pt")["step"] == final["step"]
    if algo not in ("sac", "bc"):
        assert -1.0 <= final["eval/reward_corr_replay"] <= 1.0
        load_reward_file(run / REWARD_FILE)


@pytest.mark.parametrize("algo", ["sac", "bc", "dac", "airl", "gcl", "gac"])
def test_every_dmc_algorithm_trains_on_cuda(tmp_path, algo) -> None:
    demos = save_reach_demonstrations(tmp_path / "demos.pt", 2)
    extra = [] if algo == "sac" else [f"demos={demos}", "num_demos=1"]
    cfg = compose_train(
        ["env=mock_reach", f"algo={algo}", "experiment=smoke", "device=cuda", *extra]
    )
    final = make_workspace(cfg, tmp_path / "run").train()
    assert final["status"] == "finished" and np.isfinite(final["eval/episode_reward"])
    _check_what_the_run_wrote(tmp_path / "run", algo, final)


@pytest.mark.parametrize("algo", ["bc", "dac", "airl", "gcl", "gac"])
def test_every_algorithm_trains_from_pixels_on_cuda(tmp_path, algo) -> None:
    """The pixel path on CUDA: frame replay batches, random shifts, encoder features, heads."""
    from gac.data.demos import save_demonstrations

    demos = save_demonstrations(
        tmp_path / "demos.pt", pixel_demos(30, (9, 32, 32), "cartpole_swingup_pixels")
    )
    cfg = compose_train(
        ["env=cartpole_swingup_pixels", f"algo={algo}", "experiment=smoke", f"demos={demos}"]
        + ["env.image_size=32", "num_steps=24", "rl.seed_steps=12", "rl.batch_size=8"]
        + ["rl.eval_every_steps=24", "rl.num_eval_episodes=1", "rl.num_final_eval_episodes=1"]
        + ["device=cuda"]
    )
    final = make_workspace(cfg, tmp_path / "run").train()
    assert final["status"] == "finished" and np.isfinite(final["eval/episode_reward"])
    _check_what_the_run_wrote(tmp_path / "run", algo, final)
