# Reward transfer (Table 3): SAC from scratch on a source run's frozen learned reward
# (gac.algos.transfer.FrozenRewardSAC). gac-transfer run=<source> env=<target> sets these:
#   gac-train algo=transfer env=walker_walk_slippery algo.source=<gac|gcl|airl run dir>
name: transfer
source: ???                   # the source run directory (its reward.pt and config.yaml)
dmc:
  _target_: gac.algos.transfer.FrozenRewardSAC
  obs_shape: ???
  action_dim: ???
  source: ${algo.source}
  device: ${device}
  seed: ${seed}
  sac:                        # the shared SAC learner, from the rl preset (as algo=sac)
    hidden_dim: ${rl.hidden_dim}
    hidden_depth: ${rl.hidden_depth}
    lr: ${rl.lr}
    init_temperature: null    # null: the source run's (each reward re-optimised at the temperature it was learned with)
    tau: ${rl.tau}
    target_update_every_steps: ${rl.target_update_every_steps}
    actor_update_every_steps: ${rl.actor_update_every_steps}
    discount: ${rl.discount}
    log_std_bounds: ${rl.log_std_bounds}
