# Reward transfer (Table 3): SAC from scratch on a source run's frozen learned reward
# (gac.algos.transfer.FrozenRewardSAC). gac-transfer run=<source> env=<target> sets these:
#   gac-train algo=transfer env=walker_walk_slippery algo.source=<gac|gcl|airl run dir>
defaults:
  - base/dmc_agent@dmc      # obs_shape, action_dim, device, seed
  - base/sac_learner@dmc.sac  # the shared SAC learner, sized by the rl preset
  - _self_
name: transfer
source: ???                   # the source run directory (its reward.pt and config.yaml)
reward_file: null             # null: the source's reward.pt; else another of its rewards (gac-transfer reward=<step>: rewards/reward_<step>.pt)
dmc:
  _target_: gac.algos.transfer.FrozenRewardSAC
  source: ${algo.source}
  reward_file: ${algo.reward_file}
  reward_snapshots: final     # final | mean: SAC on the mean of every rewards/reward_<step>.pt the source saved (the time-average of the game's rewards)
                              # | running_mean: at step t the mean of the snapshots saved by the source's step t (the whole mean after the last)
  reward_ensemble: null       # diagnostics (issue 39): [reward files]: SAC on the combine of the source's reward and these
  reward_ensemble_combine: mean  # mean | min
  reward_scale: 1.0           # SAC maximises reward_scale * r + reward_shift (scale > 0)
  reward_shift: 0.0
  demos_in_replay: false      # true: the replay starts with the source's demonstrations
  sac:                        # the shared SAC learner (conf/algo/base/sac_learner.yaml), as algo=sac's, bar:
    init_temperature: null    # null: the source run's (each reward re-optimised at the temperature it was learned with)
