# The Slurm path on one machine (submitit's local executor): jobs run as local processes with
# the same submission, signals and requeue logic as on a cluster.
#   gac-train -m hydra/launcher=slurm_local seed=0,1 ...
defaults:
  - submitit_local
timeout_min: 60
gpus_per_node: 0
cpus_per_task: 1
