# @package _global_
# Tiny budgets for tests and quick checks: `gac-train experiment=smoke ...`.
num_steps: 200
progress: false
rl:
  seed_steps: 100
  batch_size: 32
  hidden_dim: 32
  eval_every_steps: 100
  num_eval_episodes: 2
  log_every_steps: 50
  checkpoint_every_steps: 100
score:                    # learned Q-gradients (unused with score=exact)
  hidden_dim: 32
  batch_size: 16
