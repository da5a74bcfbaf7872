# GAC on DMC at rl=cpu (~1e5-step budgets, 2 CPU cores): merged into algo.dmc by conf/algo/gac.yaml
# (the rl preset picks this file). The authors' reward cadence with rates that let the reward move
# and the Q-gradients converge within the budget (docs/imitation.md); rl=paper's file has the
# authors' values. Set any of them as algo.dmc.<key>=...
reward_lr: 1.0e-4           # Adam on Eq. 7 every N_theta = 20 env steps (the authors' 1e-5 moves theta by <= 4e-3 in 8000 steps)
initial_batch_size: 1024    # learner x0~ ~ P_0, a0~ ~ pi per reward step (the authors')
warmup_updates: 0           # g_psi-only updates before the first reward / SAC step (the authors': 100)
sac:
  init_temperature: 0.01    # SAC's under GAC (the authors'): the sigmoid reward spreads little
