# Slurm through submitit (Hydra's submitit launcher; pip install -e '.[cluster]'):
#   gac-train -m hydra/launcher=slurm hydra.launcher.partition=<p> experiment=table2_paper device=cuda
# Each job is one run directory of the sweep; submitit's SIGUSR2 (sbatch --signal, signal_delay_s
# before the time limit) makes the run checkpoint at its next consistent point, and submitit
# requeues it (up to max_num_timeout times after time-outs): the requeued job resumes from
# latest.pt. A SIGTERM alone also checkpoints the run, but submitit only logs it (no requeue).
defaults:
  - submitit_slurm
partition: null               # your partition
gpus_per_node: 1
cpus_per_task: 4
tasks_per_node: 1
mem_gb: 32
timeout_min: 720              # 12 h per job; longer runs are requeued and resume
signal_delay_s: 120           # SIGUSR2 this long before the time limit
max_num_timeout: 20           # requeues after time-outs
additional_parameters: {}     # e.g. {account: ..., qos: ...}
