"""The Keane-Wolpin (1997, extended) occupational-choice model as an exact MaxEnt DDC problem.

Modules: `params` (tables, the 63 reward parameters), `states` (period-by-period enumeration with
child indices), `reward` (values and exact Jacobian), `solve` (soft backward induction and the fused
Q-gradient / score pass), `simulate` (initial conditions, agents, occupancies), `paths` (rewards
along fixed trajectories), `metrics` (Table 1), `counterfactual` (Figure 1).
"""

from gac.envs.kw.occupancy import state_occupancy
from gac.envs.kw.params import ACTIONS, KWParams, edit_theta, load_params, parameter_scale
from gac.envs.kw.simulate import Demos, initial_distribution, simulate
from gac.envs.kw.solve import KWModel, ScoreQuery, Solution, backward_pass, solve
from gac.envs.kw.states import KWStateSpace

__all__ = [
    "ACTIONS",
    "Demos",
    "KWModel",
    "KWParams",
    "KWStateSpace",
    "ScoreQuery",
    "Solution",
    "backward_pass",
    "edit_theta",
    "initial_distribution",
    "load_params",
    "parameter_scale",
    "simulate",
    "solve",
    "state_occupancy",
]
