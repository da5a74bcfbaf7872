"""Reward transfer (Table 3) through the real configs on the mock task: SAC on a source run's
frozen reward, DIRECT, resume, the gac-transfer command and its refusals."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from gac.errors import UserError
from gac.run.checkpoint import load_checkpoint
from gac.run.logging import read_metrics
from gac.workspace import make_workspace
from tests.conftest import compose_train, eval_returns_by_hand
from tests.workspaces.imitation_demos import save_reach_demonstrations

TRANSFER = ["env=mock_reach", "experiment=smoke", "num_steps=300", "progress=false"]


@pytest.fixture(scope="module")
def sources(tmp_path_factory) -> dict[str, Path]:
    """Finished smoke runs on mock_reach: gac (a learned reward, SAC temperature 0.01), dac and
    sac (none)."""
    root = tmp_path_factory.mktemp("sources")
    demos = save_reach_demonstrations(root / "demos.pt", 2)
    runs = {}
    for algo in ("gac", "dac", "sac"):
        extra = [f"demos={demos}", "num_demos=1"] if algo != "sac" else []
        if algo == "gac":  # GAC's own SAC temperature, as experiment=table2_cpu sets it
            extra.append("algo.dmc.sac.init_temperature=0.01")
        run = root / algo
        make_workspace(compose_train([*TRANSFER, f"algo={algo}", *extra]), run).train()
        runs[algo] = run
    return runs


def _flat(module: torch.nn.Module) -> torch.Tensor:
    return torch.nn.utils.parameters_to_vector(module.parameters()).detach().clone()


def test_sac_trains_on_the_frozen_reward_and_reports_the_true_return(tmp_path, sources) -> None:
    cfg = compose_train([*TRANSFER, "algo=transfer", f"algo.source={sources['gac']}"])
    ws = make_workspace(cfg, tmp_path)
    reward_before = _flat(ws.agent.reward_net)
    actor_before = _flat(ws.agent.sac.actor)
    final = ws.train()
    assert torch.equal(_flat(ws.agent.reward_net), reward_before)  # frozen
    assert not torch.equal(_flat(ws.agent.sac.actor), actor_before)  # SAC trained
    source_reward = load_checkpoint(sources["gac"] / "reward.pt")["state_dict"]
    for k, v in ws.agent.reward_net.state_dict().items():
        torch.testing.assert_close(v, source_reward[k], rtol=0, atol=0)
    # the logged return is the env's true reward, recomputed by hand on the same seed
    returns = eval_returns_by_hand(ws, 300, ws.num_eval_episodes(300))  # the final: 20
    assert final["eval/episode_reward"] == pytest.approx(sum(returns) / len(returns))
    assert "eval/reward_corr_replay" in final  # the frozen reward against the true one
    # SAC's critic saw the frozen reward, not the env's: its batch reward is r_theta's range
    assert ws.agent.sac.reward_fn == ws.agent.policy_reward


def test_the_transfer_sac_starts_at_the_source_temperature_unless_given(tmp_path, sources) -> None:
    base = [*TRANSFER, "algo=transfer", f"algo.source={sources['gac']}"]
    assert compose_train(base).rl.init_temperature != 0.01  # the preset's is not the source's
    ws = make_workspace(compose_train(base), tmp_path / "default")
    assert ws.agent.sac.alpha.item() == pytest.approx(0.01)
    ws = make_workspace(
        compose_train([*base, "algo.dmc.sac.init_temperature=0.3"]), tmp_path / "set"
    )
    assert ws.agent.sac.alpha.item() == pytest.approx(0.3)


def test_a_resumed_transfer_run_equals_an_uninterrupted_one(tmp_path, sources) -> None:
    base = [*TRANSFER, "algo=transfer", f"algo.source={sources['gac']}"]
    full = make_workspace(compose_train(base), tmp_path / "full").train()
    make_workspace(compose_train([*base, "num_steps=200"]), tmp_path / "part").train()
    resumed = make_workspace(compose_train(base), tmp_path / "part").train()
    assert resumed == full
    steps = [r["step"] for r in read_metrics(tmp_path / "part" / "metrics.jsonl")]
    assert steps == [r["step"] for r in read_metrics(tmp_path / "full" / "metrics.jsonl")]


def test_direct_evaluates_the_source_policy_without_training(tmp_path, sources) -> None:
    cfg = compose_train(
        [
            *TRANSFER,
            "algo=direct",
            f"algo.source={sources['gac']}",
            "num_steps=50",
            "rl.seed_steps=0",
        ]
    )
    ws = make_workspace(cfg, tmp_path)
    source_actor = load_checkpoint(sources["gac"] / "checkpoints" / "final.pt")["agent"]["sac"][
        "actor"
    ]
    for k, v in ws.agent.actor.state_dict().items():
        torch.testing.assert_close(v, source_actor[k], rtol=0, atol=0)
    final = ws.train()
    for k, v in ws.agent.actor.state_dict().items():  # never updated
        torch.testing.assert_close(v, source_actor[k], rtol=0, atol=0)
    returns = eval_returns_by_hand(ws, 50, int(cfg.rl.num_final_eval_episodes))
    assert final["eval/episode_reward"] == pytest.approx(sum(returns) / len(returns))


@pytest.mark.parametrize("algo", ["dac", "sac"])
def test_sources_without_a_transferable_reward_are_refused(tmp_path, sources, algo) -> None:
    cfg = compose_train([*TRANSFER, "algo=transfer", f"algo.source={sources[algo]}"])
    with pytest.raises(UserError, match=f"is a {algo} run, which learns no transferable reward"):
        make_workspace(cfg, tmp_path)


def test_gac_transfer_command(tmp_path, sources, command) -> None:
    def gac_transfer(*args: str):
        return command("gac-transfer", list(args), cwd=tmp_path)

    ok = gac_transfer(
        f"run={sources['gac']}", "env=mock_reach", "num_steps=200", "experiment=smoke",
        "progress=false",
    )  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    (run,) = (tmp_path / "outputs" / "transfer" / "mock_reach" / "gac").iterdir()
    cfg = (run / "config.yaml").read_text()
    assert f"source: {sources['gac']}" in cfg and "name: transfer" in cfg
    assert json.loads((run / "metrics.json").read_text())["step"] == 200
    direct = gac_transfer(
        f"run={sources['gac']}", "env=mock_reach", "mode=direct", "experiment=smoke"
    )
    assert direct.returncode == 0, direct.stderr
    for args, message in [
        ([f"run={sources['dac']}", "env=mock_reach"], "learns no transferable reward"),
        ([f"run={sources['gac']}", "env=cartpole_swingup"], "obs dim 2 and action dim 1"),
        ([f"run={sources['gac']}", "env=gridworld"], "is not a DMC env"),
        ([f"run={sources['gac']}", "env=no_such_env"], "unknown env 'no_such_env'"),
        ([f"run={tmp_path}", "env=mock_reach"], "not a gac run directory"),
        ([f"run={sources['gac']}", "env=mock_reach", "mode=both"], "mode must be one of reward"),
        (["run=expert:walker_walk", "env=walker_walk_slippery"], "no learned reward to transfer"),
        (["run=expert:no_such_env", "env=mock_reach", "mode=direct"], "no shipped expert"),
    ]:
        out = gac_transfer(*args)
        assert out.returncode == 2 and message in out.stderr and "Traceback" not in out.stderr, (
            args,
            out.stderr,
        )


def test_direct_from_the_shipped_expert_acts_with_its_actor_and_reports_it(tmp_path) -> None:
    from gac.experts import expert_info, load_expert_actor
    from gac.report import write_report

    cfg = compose_train(
        [
            "env=walker_walk_slippery",
            "algo=direct",
            "algo.source=expert:walker_walk",
            "num_steps=20",
            "rl.seed_steps=0",
            "rl.num_final_eval_episodes=1",
            "progress=false",
        ]
    )
    ws = make_workspace(cfg, tmp_path / "sweep" / "direct")
    expert = load_expert_actor("walker_walk").state_dict()
    final = ws.train()
    for k, v in ws.agent.actor.state_dict().items():  # the shipped actor, never updated
        torch.testing.assert_close(v, expert[k], rtol=0, atol=0)
    (by_hand,) = eval_returns_by_hand(ws, 20, 1)
    assert final["eval/episode_reward"] == pytest.approx(by_hand)
    write_report(tmp_path / "sweep")
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    (entry,) = doc["source"]["walker_walk_slippery"]["direct (expert)"]
    assert (entry["run"], entry["env"]) == ("expert:walker_walk", "walker_walk")
    assert entry["algo"] == "sac (shipped expert)"
    assert entry["return"] == expert_info("walker_walk")["eval_return"]
    # a shipped expert whose shapes differ from the target's is refused
    with pytest.raises(UserError, match="shipped expert of walker_walk has obs dim 24"):
        make_workspace(
            compose_train(
                ["env=cartpole_swingup", "algo=direct", "algo.source=expert:walker_walk"]
            ),
            tmp_path / "cartpole",
        )


def test_the_report_labels_transfer_columns_by_their_source(tmp_path, sources) -> None:
    from gac.report import write_report

    for algo in ("transfer", "direct"):
        cfg = compose_train(
            [*TRANSFER, f"algo={algo}", f"algo.source={sources['gac']}", "num_steps=100"]
        )
        make_workspace(cfg, tmp_path / "sweep" / algo).train()
    write_report(tmp_path / "sweep")
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    assert set(doc["results"]["mock_reach"]) == {"gac reward", "direct"}
    # each row records the source run it re-used, with the source's own final return
    source_final = json.loads((sources["gac"] / "metrics.json").read_text())
    for algo in ("gac reward", "direct"):
        (entry,) = doc["source"]["mock_reach"][algo]
        assert entry["run"] == str(sources["gac"]) and entry["algo"] == "gac"
        assert (entry["env"], entry["num_demos"]) == ("mock_reach", 1)
        assert entry["return"] == source_final["eval/episode_reward"]
    assert str(sources["gac"]) in (tmp_path / "sweep" / "report.md").read_text()
    # the summary files alone (a source run since deleted) report the same: source.json
    for algo in ("transfer", "direct"):
        copy = tmp_path / "kept" / algo
        copy.mkdir(parents=True)
        for name in ("metrics.json", "metrics.jsonl", "source.json"):
            shutil.copy(tmp_path / "sweep" / algo / name, copy / name)
        cfg = OmegaConf.load(tmp_path / "sweep" / algo / "config.yaml")
        cfg.algo.source = str(tmp_path / "deleted")
        OmegaConf.save(cfg, copy / "config.yaml")
    write_report(tmp_path / "kept")
    kept = json.loads((tmp_path / "kept" / "report.json").read_text())
    assert kept["results"] == doc["results"]
    assert kept["source"]["mock_reach"]["gac reward"] == doc["source"]["mock_reach"]["gac reward"]


@pytest.mark.parametrize(
    "experiment, algo, steps",
    [
        ("table3_sources_cpu", "gac", 300000),
        ("table3_cpu", "transfer", 150000),
        ("table3_paper", "transfer", 1000000),
    ],
)
def test_table3_protocols_compose(experiment, algo, steps) -> None:
    env = "walker_walk" if "sources" in experiment else "walker_walk_slippery"
    extra = ["algo.source=/some/run"] if algo == "transfer" else []
    cfg = compose_train([f"experiment={experiment}", f"env={env}", f"algo={algo}", *extra])
    assert cfg.num_steps == steps and cfg.rl.num_final_eval_episodes == 20
    if "sources" in experiment:
        assert cfg.num_demos == 10 and cfg.score.name == "learned"
        # GAC's source reward is learned with experiment=table2_cpu's GAC settings
        assert (cfg.algo.dmc.sac.init_temperature, cfg.algo.dmc.initial_batch_size) == (0.01, 1024)
        assert cfg.algo.dmc.reward_update_until == 0.7  # of the budget: step 210000
    else:
        assert cfg.env.perturb.surface_friction == 0.2
        assert cfg.rl.name == ("paper" if "paper" in experiment else "cpu")


def test_finetune_starts_from_the_source_sac_and_keeps_the_reward_frozen(tmp_path, sources) -> None:
    from gac.report.runs import column_label

    overrides = [*TRANSFER, "algo=transfer_finetune", f"algo.source={sources['gac']}"]
    cfg = compose_train(overrides)
    ws = make_workspace(cfg, tmp_path / "ft")
    source = load_checkpoint(sources["gac"] / "checkpoints" / "final.pt")["agent"]["sac"]
    for key in ("actor", "critic", "critic_target"):
        for k, v in getattr(ws.agent.sac, key).state_dict().items():
            torch.testing.assert_close(v, source[key][k], rtol=0, atol=0)
    assert ws.agent.sac.log_alpha.item() == pytest.approx(float(source["log_alpha"]))
    reward_before, actor_before = _flat(ws.agent.reward_net), _flat(ws.agent.sac.actor)
    ws.train()
    assert torch.equal(_flat(ws.agent.reward_net), reward_before)
    assert not torch.equal(_flat(ws.agent.sac.actor), actor_before)
    assert column_label(cfg) == "gac reward (from its policy)"
    assert column_label(compose_train([*TRANSFER, "algo=transfer", "algo.source=x"])) == (
        "transfer reward"  # an unreadable source: the label says so
    )
    with pytest.raises(UserError, match="does not fit this run's"):
        make_workspace(compose_train([*overrides, "rl.hidden_dim=16"]), tmp_path / "x")


def test_gac_transfer_modes_pick_their_algo(sources) -> None:
    from omegaconf import OmegaConf

    from gac.commands.transfer_run import transfer_overrides
    from tests.conftest import CONF_DIR

    for mode, algo in (("reward", "transfer"), ("finetune", "transfer_finetune")):
        args = OmegaConf.create(
            {"run": str(sources["gac"]), "env": "mock_reach", "mode": mode, "num_steps": None,
             "seed": None}
        )  # fmt: skip
        assert f"algo={algo}" in transfer_overrides(args, [], CONF_DIR)
