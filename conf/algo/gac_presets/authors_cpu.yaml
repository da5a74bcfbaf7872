# GAC on DMC at rl=authors_cpu: the authors' reward rate, start samples and warm-up (their SAC and g
# rates are the rl and score presets'), merged into algo.dmc by conf/algo/gac.yaml.
reward_lr: 1.0e-5           # the authors' Adam step on Eq. 7 every 20 env steps
initial_batch_size: 1024    # the authors' learner x0~ samples per reward step
warmup_updates: 100         # the authors': g_psi alone for the first 100 updates
sac:
  init_temperature: 0.01    # the authors'
