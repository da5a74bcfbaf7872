"""Integration layer: the real conf/score/learned.yaml composes and builds a ScoreLearner."""

import pytest

from gac.score import ScoreLearner
from tests.conftest import compose_train

LEARNER_KEYS = (
    "hidden_dim",
    "hidden_depth",
    "lr_q_gradient",
    "lr_score",
    "alpha_g",
    "use_score_net",
    "num_indicators",
)


@pytest.mark.parametrize(
    ("env", "discount"), [("gridworld", 0.9), ("cartpole_swingup", 0.99), ("mock_reach", 0.99)]
)
def test_learned_score_config_composes_and_builds(env, discount) -> None:
    cfg = compose_train([f"env={env}", "score=learned"])
    assert cfg.score.name == "learned"
    assert cfg.score.discount == pytest.approx(discount)
    assert cfg.score.num_q_updates >= 1 and cfg.score.batch_size >= 1
    assert cfg.score.reward_grad in ("auto", "func", "closed_form")
    kwargs = {k: cfg.score[k] for k in LEARNER_KEYS} | {"hidden_dim": 16}
    learner = ScoreLearner(3, 2, 10, cfg.score.discount, **kwargs)
    assert learner.gamma == pytest.approx(discount)
    assert learner.alpha_g == cfg.score.alpha_g
