# Reward transfer re-optimised from the source's own policy: algo=transfer with SAC started from
# the source run's SAC networks and temperature (gac.algos.transfer.FrozenRewardSAC, start=source)
# instead of from scratch; the source's rl preset (the same network sizes) is required.
#   gac-transfer run=<gac|gcl|airl run> env=walker_walk_slippery mode=finetune
#   gac-train algo=transfer_finetune env=walker_walk_slippery algo.source=<run dir>
defaults:
  - transfer
  - _self_
dmc:
  start: source
