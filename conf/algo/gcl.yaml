# Guided Cost Learning (Finn et al., 2016): the Monte Carlo estimate of Eq. 8 with importance
# weights over learner samples. Each environment family reads its own section.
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
  obs_shape: ???              # filled at runtime from the env: (D,) states, (C, H, W) pixels
  action_dim: ???             # filled at runtime from the env
  demonstrations: ???         # the Workspace passes the loaded demos=<file> (num_demos=<k>)
  device: ${device}
  seed: ${seed}
  sac:                        # the shared SAC learner (gac.algos.sac.SAC), from the rl preset
    hidden_dim: ${rl.hidden_dim}
    hidden_depth: ${rl.hidden_depth}
    lr: ${rl.lr}
    init_temperature: ${rl.init_temperature}
    tau: ${rl.tau}
    target_update_every_steps: ${rl.target_update_every_steps}
    actor_update_every_steps: ${rl.actor_update_every_steps}
    discount: ${rl.discount}
    log_std_bounds: ${rl.log_std_bounds}
    augment_pad: ${oc.select:env.augment_pad,0}  # random-shift pixels by up to N (pixel envs: 4, DrQ); 0 from states
  reward_hidden_dim: 64       # r_theta: [x, a] -> 64 -> 1 with a sigmoid output (as GAC's)
  reward_hidden_depth: 1
  reward_sigmoid: true
  reward_lr: 3.0e-4           # Adam step size of the reward (as DAC's and AIRL's)
  reward_update_every_steps: 1  # one Monte Carlo Eq. 8 step per env step
  expert_batch_size: null     # null: the replay batch size
