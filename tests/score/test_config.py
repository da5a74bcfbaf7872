"""Integration layer: the real conf/score/learned.yaml composes and builds a ScoreLearner."""

from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from gac.score import ScoreLearner
from tests.conftest import CONF_DIR, compose_train

CONF = Path(CONF_DIR)
LEARNED_YAML = OmegaConf.to_container(OmegaConf.load(CONF / "score" / "learned.yaml"))
LEARNER_KEYS = (
    "hidden_dim",
    "hidden_depth",
    "lr_q_gradient",
    "lr_score",
    "alpha_g",
    "use_score_net",
    "num_indicators",
    "target_update_every",
)


def expected_discount(env: str) -> float:
    """What learned.yaml's `discount` interpolation should give: the env's `gamma`, else the
    default rl preset's `discount` (train.yaml's defaults pick `rl: cpu`)."""
    env_cfg = OmegaConf.load(CONF / "env" / f"{env}.yaml")
    if "gamma" in env_cfg:
        return float(env_cfg.gamma)
    defaults = OmegaConf.to_container(OmegaConf.load(CONF / "train.yaml").defaults)
    (rl,) = [d["rl"] for d in defaults if isinstance(d, dict) and "rl" in d]
    preset = OmegaConf.load(CONF / "rl" / f"{rl}.yaml")
    if "discount" not in preset:  # the shared value, from the base the presets compose
        preset = OmegaConf.load(CONF / "rl" / "base" / "common.yaml")
    return float(preset.discount)


@pytest.mark.parametrize(
    ("env", "discount"), [("gridworld", 0.9), ("cartpole_swingup", 0.99), ("mock_reach", 0.99)]
)
def test_learned_score_config_composes_and_builds(env, discount) -> None:
    cfg = compose_train([f"env={env}", "score=learned"])
    score = OmegaConf.to_container(cfg.score, resolve=True)
    # every literal field of learned.yaml comes through unchanged; the discount is interpolated
    literal = {k: v for k, v in LEARNED_YAML.items() if not str(v).startswith("${")}
    assert set(literal) == set(LEARNED_YAML) - {"discount"}
    assert set(score) == set(LEARNED_YAML)
    for key, value in literal.items():
        assert score[key] == value and type(score[key]) is type(value), key
    assert score["discount"] == pytest.approx(expected_discount(env))
    assert score["discount"] == pytest.approx(discount)

    kwargs = {k: score[k] for k in LEARNER_KEYS} | {"hidden_dim": 16}
    learner = ScoreLearner(3, 2, 10, score["discount"], **kwargs)
    assert learner.gamma == pytest.approx(discount)
    assert learner.alpha_g == LEARNED_YAML["alpha_g"]
    assert learner.target_update_every == LEARNED_YAML["target_update_every"]
    assert (learner.score_net is not None) == LEARNED_YAML["use_score_net"]
    assert learner.q_gradient_opt.param_groups[0]["lr"] == LEARNED_YAML["lr_q_gradient"]
    linears = [m for m in learner.q_gradient_net.modules() if isinstance(m, torch.nn.Linear)]
    assert len(linears) == LEARNED_YAML["hidden_depth"] + 1
    assert linears[0].in_features == 3 + 2 + LEARNED_YAML["num_indicators"]
    assert linears[0].out_features == 16 and linears[-1].out_features == 10
