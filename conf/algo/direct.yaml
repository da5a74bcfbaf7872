# DIRECT (Table 3's baseline): the source run's policy evaluated in the target env, no training
# (gac.algos.transfer.SourcePolicy). gac-transfer run=<source> env=<target> mode=direct sets it:
#   gac-train algo=direct env=walker_walk_slippery algo.source=<run dir> num_steps=1000
defaults:
  - base/dmc_agent@dmc      # obs_shape, action_dim, device, seed
  - _self_
name: direct
source: ???                   # the source run directory (its checkpoint's SAC actor), or
                              # expert:<env> for the shipped expert (gac/experts/<env>/actor.pt)
dmc:
  _target_: gac.algos.transfer.SourcePolicy
  source: ${algo.source}
