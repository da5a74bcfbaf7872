# Guided Cost Learning (Finn et al., 2016): the Monte Carlo estimate of Eq. 8 with importance
# weights over learner samples. Each environment family reads its own section.
defaults:
  - base/dmc_agent@dmc      # obs_shape, action_dim, device, seed
  - base/sac_learner@dmc.sac  # the shared SAC learner, sized by the rl preset
  - _self_
name: gcl
kw:                       # Keane-Wolpin (gac.algos.kw.estimators.GCLObjective)
  _target_: gac.algos.kw.build.gcl   # the estimator's builder (gac/algos/kw/build.py)
  lr: 0.1                 # Adam step size on u = (theta - theta_init) / scale
  optimizer: adam
  l2: 0.0
  num_samples: 100        # learner trajectories per sampling round
  resample_every: 10      # gradient steps between sampling rounds (importance-weighted reuse)
dmc:                          # DeepMind Control (gac.algos.gcl.GCL): Eq. 8 with importance weights
  _target_: gac.algos.gcl.GCL
  demonstrations: ???         # the Workspace passes the loaded demos=<file> (num_demos=<k>)
  reward_hidden_dim: 64       # r_theta: [x, a] -> 64 -> 1 with a sigmoid output (as GAC's)
  reward_hidden_depth: 1
  reward_sigmoid: true
  reward_state_only: false    # true: the reward reads the state alone (as algo=gac's algo.dmc.reward_state_only)
  reward_lr: 3.0e-4           # Adam step size of the reward (as DAC's and AIRL's)
  reward_update_every_steps: 1  # one Monte Carlo Eq. 8 step per env step
  expert_batch_size: null     # null: the replay batch size
