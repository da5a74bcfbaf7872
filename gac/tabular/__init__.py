"""Exact Bellman-score theory on tabular MDPs (Sections 2-4.2 of the paper).

Index conventions: Q[x, a] (infinite horizon) or Q[t, x, a] with t = steps remaining and Q[0] = r
(finite horizon); Q-gradients and scores append a trailing theta axis: G[..., x, a, k].
"""

from gac.tabular.counterfactual import (
    CounterfactualComparison,
    compare_counterfactual,
    counterfactual_log_policy,
)
from gac.tabular.demonstrations import Demonstrations, demo_log_likelihood, sample_demonstrations
from gac.tabular.irl import (
    IRLResult,
    expected_log_likelihood,
    fit_maxent_irl,
    likelihood_gradient,
    maxent_irl_gradient,
    reward_mse_after_shift,
)
from gac.tabular.mdp import TabularMDP
from gac.tabular.occupancy import conditional_occupancy, occupancy, state_marginals
from gac.tabular.problem import (
    TabularProblem,
    load_tabular_problem,
    make_problem,
    save_tabular_problem,
)
from gac.tabular.rewards import LinearReward, ModuleReward, Reward, TorchReward, tabular_reward
from gac.tabular.score import (
    bellman_score,
    policy_q_gradient,
    q_gradient,
    score_from_q_gradient,
    score_operator,
)
from gac.tabular.soft_vi import (
    ConvergenceError,
    log_soft_policy,
    soft_bellman,
    soft_policy,
    soft_q,
    soft_q_values,
    soft_value,
)

__all__ = [
    "CounterfactualComparison",
    "ConvergenceError",
    "Demonstrations",
    "IRLResult",
    "LinearReward",
    "ModuleReward",
    "Reward",
    "TabularMDP",
    "TabularProblem",
    "TorchReward",
    "bellman_score",
    "compare_counterfactual",
    "conditional_occupancy",
    "counterfactual_log_policy",
    "demo_log_likelihood",
    "expected_log_likelihood",
    "fit_maxent_irl",
    "likelihood_gradient",
    "load_tabular_problem",
    "log_soft_policy",
    "make_problem",
    "maxent_irl_gradient",
    "occupancy",
    "policy_q_gradient",
    "q_gradient",
    "reward_mse_after_shift",
    "sample_demonstrations",
    "save_tabular_problem",
    "score_from_q_gradient",
    "score_operator",
    "soft_bellman",
    "soft_policy",
    "soft_q",
    "soft_q_values",
    "soft_value",
    "state_marginals",
    "tabular_reward",
]
