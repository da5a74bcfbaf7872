# Guided Cost Learning (Finn et al., 2016): the Monte Carlo estimate of Eq. 8 with importance
# weights over learner samples. Each environment family reads its own section.
name: gcl
kw:                       # Keane-Wolpin (gac.algos.kw_estimators.GCLObjective)
  lr: 0.1                 # Adam step size on u = (theta - theta_init) / scale
  optimizer: adam
  l2: 0.0
  num_samples: 100        # learner trajectories per sampling round
  resample_every: 10      # gradient steps between sampling rounds (importance-weighted reuse)
