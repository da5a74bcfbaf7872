# An 8x8 stochastic gridworld with a linear reward on terrain colours and a goal (gac.envs.gridworld).
name: gridworld
family: tabular
workspace: gac.workspaces.tabular.TabularWorkspace
num_steps: 300            # IRL gradient steps
size: 8
slip: 0.1                 # probability that a move is replaced by a uniformly random one
num_colors: 3             # terrain types; d = num_colors + 1 reward features (the last: goal)
gamma: 0.9
horizon: null             # null: infinite horizon; an int T: finite horizon (T + 1 decisions)
theta_true: null          # null: colours 0, -0.5, -1 and goal +2
layout_seed: 0            # seeds the terrain layout (fixed across run seeds)
num_demos: 100            # demonstration trajectories from the soft-optimal policy (run seed)
demo_length: 60           # infinite horizon only: truncation length (gamma^L = 0.0018)
demos: null               # optional path to demonstrations (.npz or .csv, gac.tabular.demonstrations) instead of sampling
fixed_params: [color_0]   # held at 0 (their true value): the colours' one-hot features sum to 1, so
                          # a constant reward shift is not identified without this normalisation
contrasts:                # reward differences reported with standard errors in theta.json
  color_1_minus_color_2: {color_1: 1.0, color_2: -1.0}
counterfactual_delta: [0.0, 0.0, 0.0, 0.2]   # theta' - theta for the Eq. 9 check (null: none)
problem:                  # what the workspace builds: a gac.tabular.problem.TabularProblem
  _target_: gac.envs.gridworld.make_gridworld
  size: ${..size}
  slip: ${..slip}
  num_colors: ${..num_colors}
  gamma: ${..gamma}
  horizon: ${..horizon}
  theta_true: ${..theta_true}
  seed: ${..layout_seed}
log_every_steps: 10
checkpoint_every_steps: 50
