"""Score-learning (Sec. 4, Algorithm 2): Q-gradient and score nets, per-sample reward gradients."""

from gac.score.batch import DiscreteActionDist, TransitionBatch
from gac.score.learner import ScoreLearner, score_learning
from gac.score.losses import (
    expected_over_actions,
    q_gradient_loss,
    q_gradient_target,
    score_loss,
    score_target,
    soft_update,
)
from gac.score.networks import QGradientNet, RewardMLP, ScoreNet
from gac.score.reward_grad import num_params, per_sample_reward_grad, write_flat_grad

__all__ = [
    "DiscreteActionDist",
    "QGradientNet",
    "RewardMLP",
    "ScoreLearner",
    "ScoreNet",
    "TransitionBatch",
    "expected_over_actions",
    "num_params",
    "per_sample_reward_grad",
    "q_gradient_loss",
    "q_gradient_target",
    "score_learning",
    "score_loss",
    "score_target",
    "soft_update",
    "write_flat_grad",
]
