"""Every imitation algorithm x the mock task through the real Hydra configs (experiment=smoke),
the GAC config errors, the learned reward saved with the run, and the gac-train command."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra.errors import InstantiationException

from gac.algos.reward_file import export_reward, load_reward_file
from gac.errors import UserError
from gac.run.checkpoint import load_checkpoint
from gac.run.logging import read_metrics
from gac.run.run_dir import REWARD_FILE
from gac.settings.resolvers import steps_of
from gac.workspace import NotAvailableError, make_workspace
from gac.workspaces.reward_diagnostics import reward_correlation
from tests.conftest import compose_train
from tests.workspaces.imitation_demos import save_reach_demonstrations

ALGOS = ["bc", "dac", "airl", "gcl", "gac"]
GAC_SCORE = ["score=learned_cpu"]  # what the DMC env picks at rl=cpu, named


@pytest.fixture(scope="module")
def demos_path(tmp_path_factory) -> Path:
    return save_reach_demonstrations(tmp_path_factory.mktemp("demos") / "demos.pt", 2)


def overrides(algo: str, demos: Path) -> list[str]:
    out = [
        "env=mock_reach",
        f"algo={algo}",
        "experiment=smoke",
        "num_steps=300",
        f"++demos={demos}",
        "++num_demos=1",
    ]
    return out + (GAC_SCORE if algo == "gac" else [])


@pytest.mark.parametrize("algo", ALGOS)
def test_every_algo_runs_through_the_real_configs(algo: str, demos_path: Path, tmp_path) -> None:
    cfg = compose_train(overrides(algo, demos_path))
    ws = make_workspace(cfg, tmp_path)
    assert type(ws.agent).__name__ == algo.upper()
    final = ws.train()
    assert final["step"] == 300 and math.isfinite(final["eval/episode_reward"])
    if algo != "bc":  # learned-reward agents report how their reward tracks the true one
        # the logged value is the Pearson correlation of the final learned reward with the true
        # one on the replay sample drawn at the last evaluation (step 300), recomputed here
        assert len(ws.replay) == 300
        batch = ws.replay.sample(300, np.random.default_rng(300), ws.device)
        with torch.no_grad():
            learned = ws.agent.learned_reward()(batch.obs, batch.action).flatten().double()
        learned, true = learned.numpy(), batch.reward.flatten().double().numpy()
        assert learned.std() > 0 and true.std() > 0  # not the degenerate "0.0" fallback
        assert final["eval/reward_corr_replay"] == pytest.approx(
            np.corrcoef(learned, true)[0, 1], rel=1e-6, abs=1e-9
        )
    else:
        assert "eval/reward_corr_replay" not in final
    # training itself leaves the learned reward beside the checkpoints, for gac-transfer
    assert (tmp_path / REWARD_FILE).is_file() == (algo != "bc")
    rows = [
        r
        for r in read_metrics(tmp_path / "metrics.jsonl")
        if "train/actor_loss" in r or "train/bc_loss" in r
    ]
    assert rows, "no train/* metrics logged"
    assert all(math.isfinite(v) for r in rows for k, v in r.items() if k.startswith("train/"))
    if algo == "bc":  # BC fits the demonstrations: its loss (negative log-likelihood) falls
        assert rows[-1]["train/bc_loss"] < rows[0]["train/bc_loss"]
    agent_state = load_checkpoint(tmp_path / "checkpoints" / "final.pt")["agent"]
    if algo != "bc":  # the learned reward is in the checkpoint and exports to reward.pt
        assert {"reward", "reward_kwargs"} <= agent_state.keys()
        net = load_reward_file(export_reward(tmp_path))
        x, a = torch.zeros(3, 2), torch.zeros(3, 1)
        torch.testing.assert_close(net(x, a), ws.agent.reward_net(x, a))
        assert (tmp_path / REWARD_FILE).is_file()


def test_gac_with_exact_scores_on_dmc_fails_clearly(demos_path: Path, tmp_path) -> None:
    cfg = compose_train(overrides("gac", demos_path)[: -len(GAC_SCORE)] + ["score=exact"])
    # hydra wraps the agent's ValueError in an InstantiationException carrying its message
    with pytest.raises((ValueError, InstantiationException), match="needs score=learned"):
        make_workspace(cfg, tmp_path)


def test_imitation_without_demonstrations_fails_clearly(tmp_path) -> None:
    cfg = compose_train(["env=mock_reach", "algo=dac", "experiment=smoke"])
    with pytest.raises(UserError, match="ships none: pass demos="):
        make_workspace(cfg, tmp_path)


def test_gac_train_command_runs_gac(demos_path: Path, tmp_path, cli) -> None:
    run_dir = tmp_path / "run"
    args = [a for a in overrides("gac", demos_path) if a != "num_steps=300"] + ["num_steps=150"]
    out = cli("gac-train", [*args, f"hydra.run.dir={run_dir}", "progress=false"])
    assert out.returncode == 0, out.stderr
    final = json.loads((run_dir / "metrics.json").read_text())
    assert final["step"] == 150 and math.isfinite(final["eval/episode_reward"])
    assert -1.0 <= final["eval/reward_corr_replay"] <= 1.0
    # the learned reward it wrote loads and is the checkpoint's
    net = load_reward_file(run_dir / REWARD_FILE)
    state = load_checkpoint(run_dir / "checkpoints" / "final.pt")["agent"]["reward"]
    for k, v in net.state_dict().items():
        torch.testing.assert_close(v, state[k], rtol=0, atol=0)


def test_reward_correlation_is_one_for_an_affine_copy_of_the_true_reward(
    demos_path: Path, tmp_path
) -> None:
    ws = make_workspace(compose_train(overrides("gcl", demos_path)), tmp_path)
    rng = np.random.default_rng(0)
    for _ in range(500):
        obs = rng.standard_normal(2).astype(np.float32)
        ws.replay.add(obs, np.zeros(1, np.float32), float(obs[0]), obs, 1.0)
    for reward, expected in ((lambda obs, action: 3.0 * obs[:, 0] - 1.0, 1.0),
                             (lambda obs, action: -obs[:, 0], -1.0)):  # fmt: skip
        assert reward_correlation(reward, ws.replay, ws.device, seed=0) == pytest.approx(expected)


def test_q_gradient_check_on_a_trained_gac_run_and_its_error_for_other_algos(
    demos_path: Path, tmp_path
) -> None:
    cfg = compose_train(overrides("gac", demos_path) + ["rl.q_gradient_check_rollouts=1"])
    ws = make_workspace(cfg, tmp_path / "gac")
    final = ws.train()  # the check also runs at every evaluation
    assert -1.0 <= final["eval/q_gradient_direction_cosine"] <= 1.0
    check = ws.check_q_gradients(num_rollouts=2)
    assert check["num_rollouts"] == 2 and check["checkpoint_step"] == 300
    assert -1.0 <= check["direction_cosine"] <= 1.0
    assert all(math.isfinite(v) for v in check.values())
    other = make_workspace(compose_train(overrides("dac", demos_path)), tmp_path / "dac")
    with pytest.raises(NotAvailableError, match="learns no Q-gradients"):
        other.check_q_gradients(num_rollouts=1)


def test_table2_cpu_experiment_composes_the_documented_protocol() -> None:
    cfg = compose_train(["experiment=table2_cpu", "env=ball_in_cup_catch", "algo=gac"])
    assert cfg.num_steps == 80000 and cfg.num_demos == 1 and cfg.score.name == "learned"
    assert cfg.demos is None  # the shipped demonstrations
    assert cfg.rl.name == "cpu" and cfg.rl.eval_every_steps == 8000  # 10 evaluation points
    assert (cfg.rl.num_eval_episodes, cfg.rl.num_final_eval_episodes) == (10, 20)
    assert cfg.score.alpha_g == 0.2 and cfg.score.hidden_dim == 256  # score=learned_cpu
    # GAC's per-task reward schedule (docs/imitation.md): ball_in_cup decays to 0 at 60% ...
    dmc = cfg.algo.dmc
    assert (dmc.sac.init_temperature, dmc.initial_batch_size) == (0.01, 1024)
    assert steps_of(cfg.num_steps, dmc.reward_update_until) == 48000
    assert cfg.algo.dmc.reward_lr_decay == "linear"
    # ... cartpole keeps the full rate and freezes at 70%; other tasks default to the freeze
    cartpole = compose_train(["experiment=table2_cpu", "env=cartpole_swingup", "algo=gac"])
    assert steps_of(cartpole.num_steps, cartpole.algo.dmc.reward_update_until) == 70000
    assert cartpole.algo.dmc.reward_lr_decay == "constant"
    other = compose_train(["experiment=table2_cpu", "env=finger_spin", "algo=sac"])
    assert other.num_steps == 100000 and other.rl.eval_every_steps == 10000
    assert "reward_update_until" not in other.algo.dmc  # GAC's schedule: GAC's alone
    gac_other = compose_train(["experiment=table2_cpu", "env=finger_spin", "algo=gac"]).algo.dmc
    assert (gac_other.reward_update_until, gac_other.reward_lr_decay) == (0.7, "constant")
    shorter = compose_train(["experiment=table2_cpu", "env=cartpole_swingup", "num_steps=5000"])
    assert shorter.rl.eval_every_steps == 500


def test_gacs_q_gradient_settings_have_one_path_on_dmc(tmp_path) -> None:
    """On DMC the env picks score=learned_<rl>; a score.<key> override reaches GAC's
    ScoreLearner (there is no second path that would replace it)."""
    base = ["env=cartpole_swingup", "algo=gac", "experiment=smoke", "rl.hidden_dim=256"]
    cfg = compose_train(base)
    assert cfg.score.name == "learned" and cfg.score.alpha_g == 0.2  # learned_cpu's
    ws = make_workspace(compose_train([*base, "score.alpha_g=0.3", "score.hidden_dim=48"]),
                        tmp_path / "a")  # fmt: skip
    (learner,) = ws.agent.learners
    first = next(m for m in learner.q_gradient_net.modules() if isinstance(m, torch.nn.Linear))
    assert learner.alpha_g == 0.3 and first.out_features == 48
    paper = compose_train(["env=cartpole_swingup", "algo=gac", "rl=paper"])
    assert (paper.score.alpha_g, paper.score.hidden_dim) == (0.005, 1024)
    assert compose_train(["env=cartpole_swingup", "score=exact"]).score.name == "exact"


def test_table2_cpu_sweeps_the_whole_protocol() -> None:
    from hydra import compose, initialize_config_dir

    from tests.conftest import CONF_DIR

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose("train", ["experiment=table2_cpu"], return_hydra_config=True)
    params = cfg.hydra.sweeper.params
    assert params.env == "cartpole_swingup,ball_in_cup_catch"
    assert params.algo == "bc,dac,airl,gcl,gac,sac" and params.seed == "0,1,2"


def test_table2_paper_is_the_authors_protocol() -> None:
    from hydra import compose, initialize_config_dir

    from tests.conftest import CONF_DIR

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose(
            "train", ["experiment=table2_paper", "env=walker_walk", "algo=gac"],
            return_hydra_config=True,
        )  # fmt: skip
    params = cfg.hydra.sweeper.params
    assert len(params.env.split(",")) == 9 and params.seed == "range(10)"
    assert cfg.num_steps == 1_000_000 and cfg.rl.num_final_eval_episodes == 20
    dmc = cfg.algo.dmc  # every row of the authors' GAC config
    assert (dmc.sac.hidden_dim, dmc.sac.lr, dmc.sac.init_temperature) == (1024, 1e-4, 0.01)
    assert (cfg.rl.batch_size, cfg.rl.seed_steps) == (1024, 5000)
    score = dmc.score  # score=learned_paper, picked by the DMC env for rl=paper
    assert (score.hidden_dim, score.batch_size, score.lr_q_gradient) == (1024, 512, 1e-4)
    assert (score.alpha_g, score.target_update_every, score.num_indicators) == (0.005, 2, 2)
    assert (dmc.reward_lr, dmc.reward_update_every_steps) == (1e-5, 20)
    assert (dmc.initial_batch_size, dmc.warmup_updates) == (1024, 100)
    # the authors' stop_reward_update is 2e6 of 8e6 steps: a quarter of the budget (an absolute
    # 2e6 never froze the reward within table2_paper's 1M steps)
    assert steps_of(cfg.num_steps, dmc.reward_update_until) == 250_000
