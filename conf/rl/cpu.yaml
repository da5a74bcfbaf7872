# SAC preset that trains in minutes on 2 CPU cores (the shared keys: conf/rl/base/common.yaml).
defaults:
  - base/common@_here_
  - _self_
name: cpu
hidden_dim: 256
batch_size: 256
lr: 3.0e-4
init_temperature: 0.1
seed_steps: 1000              # uniform random actions before the first update
# GAC (algo=gac, conf/algo/gac.yaml) at this preset's budget (~1e4 steps): the authors' reward
# cadence with rates that let the reward move and the Q-gradients converge within it. The paper
# preset has the authors' values.
gac:
  reward_lr: 1.0e-4           # Adam on Eq. 7 every N_theta = 20 env steps (the authors' 1e-5 moves theta by <= 4e-3 in 8000 steps)
  init_temperature: 0.01      # SAC's under GAC (the authors'; every protocol's): the sigmoid reward spreads little
  initial_batch_size: 1024    # learner x0~ ~ P_0, a0~ ~ pi per reward step (the authors'; every protocol's)
  warmup_updates: 0           # g_psi-only updates before the first reward / SAC step (the authors': 100)
  reward_update_until: null   # freeze r_theta after this many env steps, or this fraction of num_steps if <= 1 (the authors': 2e6 of 8e6)
