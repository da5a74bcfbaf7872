"""The DMC algorithm configs say only what is theirs: the agent header (obs_shape, action_dim,
device, seed) and the shared SAC learner come once, from conf/algo/base/, so an `rl.*` setting
reaches every algorithm's SAC by one path."""

from __future__ import annotations

from pathlib import Path

import pytest
from omegaconf import OmegaConf

from tests.conftest import CONF_DIR, compose_train

ALGO_DIR = Path(CONF_DIR) / "algo"
ON_SAC = ("dac", "airl", "gcl", "gac", "transfer", "transfer_finetune")  # dmc.sac
SOURCE = ["algo.source=/nonexistent"]  # the transfers' required source, unread by compose


def raw(path: Path) -> dict:
    """A YAML file as written (interpolations unresolved)."""
    return OmegaConf.to_container(OmegaConf.load(path), resolve=False)


def composed(algo: str, *overrides: str, env: str = "cartpole_swingup"):
    """(the whole config, the algorithm's SAC section) through the real configs."""
    extra = SOURCE if algo.startswith("transfer") else []
    cfg = compose_train([f"algo={algo}", f"env={env}", *extra, *overrides])
    return cfg, cfg.algo.dmc if algo == "sac" else cfg.algo.dmc.sac


def test_no_algo_file_repeats_the_bases() -> None:
    bases = {n: raw(ALGO_DIR / "base" / f"{n}.yaml") for n in ("dmc_agent", "sac_learner")}
    for path in sorted(ALGO_DIR.glob("*.yaml")):
        dmc = raw(path).get("dmc") or {}
        sac = dmc if path.stem == "sac" else dmc.get("sac") or {}
        for name, base, section in (("dmc_agent", bases["dmc_agent"], dmc),
                                    ("sac_learner", bases["sac_learner"], sac)):  # fmt: skip
            repeated = [k for k in section if k in base and section[k] == base[k]]
            assert not repeated, f"{path.name} repeats base/{name}'s {repeated}"


@pytest.mark.parametrize("algo", ["sac", *ON_SAC])
def test_an_rl_setting_reaches_every_algorithms_sac(algo: str) -> None:
    base = raw(ALGO_DIR / "base" / "sac_learner.yaml")
    cfg, sac = composed(algo, "rl.lr=0.0123", "rl.hidden_dim=77", "rl.tau=0.03")
    assert (sac.lr, sac.hidden_dim, sac.tau) == (0.0123, 77, 0.03)
    assert set(base) <= set(sac)  # every shared key, once
    own = {"gac": {"init_temperature", "actor_update_every_steps"}}
    own |= dict.fromkeys(("transfer", "transfer_finetune"), {"init_temperature"})
    for key in set(base) - own.get(algo, set()) - {"augment_pad"}:
        assert sac[key] == cfg.rl[key], key
    if algo == "gac":  # GAC's own temperature and actor cadence (algo.dmc.sac)
        _, gac = composed(
            "gac", "algo.dmc.sac.init_temperature=0.02", "algo.dmc.sac.actor_update_every_steps=4"
        )
        assert (gac.init_temperature, gac.actor_update_every_steps) == (0.02, 4)
    if algo.startswith("transfer"):
        assert sac.init_temperature is None  # the source run's


def test_pixel_envs_set_the_shared_learners_augmentation() -> None:
    for algo in ("sac", *ON_SAC):
        assert composed(algo, env="cartpole_swingup_pixels")[1].augment_pad == 4, algo
        assert composed(algo)[1].augment_pad == 0, algo


def test_the_rl_presets_share_one_base_and_repeat_none_of_it() -> None:
    """conf/rl/{cpu,paper,authors_cpu}.yaml compose conf/rl/base/common.yaml and set only their own values."""
    common = raw(Path(CONF_DIR) / "rl" / "base" / "common.yaml")
    for preset in ("cpu", "paper", "authors_cpu"):
        own = raw(Path(CONF_DIR) / "rl" / f"{preset}.yaml")
        assert "base/common@_here_" in own["defaults"]
        repeated = [k for k in own if k in common and own[k] == common[k]]
        assert not repeated, f"rl/{preset}.yaml repeats {repeated}"
        assert "gac" not in own and "gac" not in common  # GAC's options: conf/algo/gac*
        rl = compose_train([f"rl={preset}", "env=cartpole_swingup"]).rl
        assert rl.name == preset and rl.discount == common["discount"]


def test_the_authors_cpu_preset_has_the_authors_rates_at_cpu_widths() -> None:
    """rl=authors_cpu (issue 39): ermongroup/gac's SAC, g and reward rates, mixing, seed steps and
    warm-up, with rl=cpu's widths; the env picks score=learned_authors_cpu."""
    cfg = compose_train(["rl=authors_cpu", "env=walker_walk", "algo=gac"])
    cpu = compose_train(["rl=cpu", "env=walker_walk", "algo=gac"])
    assert (cfg.rl.lr, cfg.rl.seed_steps, cfg.rl.init_temperature) == (1e-4, 5000, 0.01)
    assert (cfg.algo.dmc.reward_lr, cfg.algo.dmc.warmup_updates) == (1e-5, 100)
    assert cfg.algo.dmc.initial_batch_size == 1024
    assert cfg.score.preset == "authors_cpu"
    assert (cfg.score.alpha_g, cfg.score.target_update_every, cfg.score.lr_q_gradient) == (
        0.005,
        2,
        1e-4,
    )
    assert (cfg.rl.hidden_dim, cfg.rl.batch_size) == (cpu.rl.hidden_dim, cpu.rl.batch_size)
    assert (cfg.score.hidden_dim, cfg.score.batch_size) == (cpu.score.hidden_dim, 128)
    assert cfg.algo.dmc.sac.lr == 1e-4 and cfg.algo.dmc.sac.init_temperature == 0.01


def test_every_learner_cpu_is_the_neg1_sources_command() -> None:
    """experiment=every_learner_cpu (issue 39's best-known walker source) composes to the
    settings of the committed neg1 sources (docs/results/runs/reward_reopt_walker/sources/
    wk150_reset60k_neg1_s*: table3_sources_cpu with num_steps=150000 and the reward learned to
    the end), the source whose snapshot mean re-teaches."""
    cfg = compose_train(["experiment=every_learner_cpu", "env=walker_walk", "algo=gac"])
    ref = compose_train(
        ["experiment=table3_sources_cpu", "env=walker_walk", "algo=gac", "num_steps=150000"]
        + [f"algo.dmc.{k}={v}" for k, v in (("reward_update_until", 1.0),
           ("sac_reset_every_steps", 60000), ("past_learner_weight", 1.0))]
    )  # fmt: skip
    assert cfg.num_steps == 150000 and cfg.rl.reward_snapshot_every_steps == 15000
    for part in ("rl", "score", "algo"):
        assert OmegaConf.to_container(cfg[part], resolve=True) == OmegaConf.to_container(
            ref[part], resolve=True
        ), part


def test_every_gac_option_has_one_home_under_its_algorithm() -> None:
    """Issue 41: GAC's DMC options are algo.dmc.<key>, declared in conf/algo/gac.yaml; the rl
    presets' files in conf/algo/gac_presets and an experiment's in conf/algo/gac_protocols set
    only keys declared there, and nothing of GAC's is under rl."""
    declared = raw(Path(CONF_DIR) / "algo" / "gac.yaml")["dmc"]
    for folder in ("gac_presets", "gac_protocols"):
        for path in sorted((Path(CONF_DIR) / "algo" / folder).glob("*.yaml")):
            values = raw(path) or {}
            unknown = [k for k in values if k not in declared]
            assert not unknown, f"{path.name} sets {unknown}, not declared in conf/algo/gac.yaml"
    for preset in ("cpu", "paper", "authors_cpu"):
        assert (Path(CONF_DIR) / "algo" / "gac_presets" / f"{preset}.yaml").is_file()
        assert "gac" not in compose_train([f"rl={preset}", "env=walker_walk", "algo=gac"]).rl
    cfg = compose_train(["env=walker_walk", "algo=gac", "algo.dmc.reward_lr=0.002"])
    assert cfg.algo.dmc.reward_lr == 0.002
