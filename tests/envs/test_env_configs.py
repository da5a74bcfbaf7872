"""The DMC env configs say only what is theirs: family, Workspace, score-learning at the rl
preset and the state / pixel protocol come once, from conf/env/base/."""

from __future__ import annotations

from pathlib import Path

import pytest
from omegaconf import OmegaConf

from tests.conftest import CONF_DIR, compose_train

ENV_DIR = Path(CONF_DIR) / "env"
DMC_ENVS = sorted(
    p.stem for p in ENV_DIR.glob("*.yaml") if "base/dmc" in p.read_text()
)  # fmt: skip


def test_every_dmc_env_extends_a_base_and_repeats_none_of_its_keys() -> None:
    assert len(DMC_ENVS) == 23
    bases = {
        name: OmegaConf.load(ENV_DIR / "base" / f"{name}.yaml") for name in ("dmc", "dmc_pixels")
    }
    for env in DMC_ENVS:
        own = OmegaConf.load(ENV_DIR / f"{env}.yaml")
        base = "dmc_pixels" if env.endswith("_pixels") else "dmc"
        assert f"base/{base}@_here_" in own.defaults, env
        inherited = {k: v for k, v in bases[base].items() if k != "defaults"}
        if base == "dmc_pixels":
            inherited = {**{k: v for k, v in bases["dmc"].items() if k != "defaults"}, **inherited}
        repeated = [k for k in own if k in inherited and own[k] == inherited[k]]
        assert not repeated, f"{env} repeats its base's {repeated}"


@pytest.mark.parametrize("env", ["walker_walk", "cartpole_swingup_pixels", "mock_reach"])
def test_a_dmc_env_composes_its_base(env: str) -> None:
    cfg = compose_train([f"env={env}"])
    assert (cfg.env.family, cfg.env.workspace) == ("dmc", "gac.workspaces.dmc.DMCWorkspace")
    assert cfg.score.name == "learned" and cfg.score.alpha_g == 0.2  # score=learned_cpu
    assert cfg.env.from_pixels == env.endswith("_pixels")
    if cfg.env.from_pixels:
        assert (cfg.env.frame_stack, cfg.env.action_repeat, cfg.env.augment_pad) == (3, 2, 4)
    assert compose_train([f"env={env}", "rl=paper"]).score.alpha_g == 0.005


def test_load_env_config_merges_the_bases_as_hydra_composes_them() -> None:
    from gac.envs.configs import load_env_config

    for env in (*DMC_ENVS, "gridworld", "kw_edu"):
        loaded = OmegaConf.to_container(load_env_config(CONF_DIR, env))
        composed = OmegaConf.to_container(compose_train([f"env={env}"]).env)
        assert loaded == composed, env
