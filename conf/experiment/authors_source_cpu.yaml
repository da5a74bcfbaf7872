# @package _global_
# A GAC reward source at the authors' rates and budget (issue 39): Algorithm 3 with
# rl=authors_cpu on ten demonstrations, 1M agent steps, the reward updated to 980k, a snapshot of
# it every 100k (each one re-optimised by experiment=reward_reopt_cpu: does reward quality grow
# with the budget?). About 9 hours on one core here; resume carries it across stops:
#   gac-train experiment=authors_source_cpu env=walker_walk algo=gac seed=0 \
#       hydra.run.dir=outputs/authors/walker_s0
defaults:
  - override /rl: authors_cpu

protocol:
  name: authors_source_cpu
  num_demos: 10
num_steps: 1000000
num_demos: ${protocol.num_demos}
num_threads: 1
rl:
  eval_every_steps: 50000
  num_final_eval_episodes: 20
  q_gradient_check_rollouts: 8
  reward_snapshot_every_steps: 100000
# the reward learned to 980k: conf/algo/gac_protocols/authors_source_cpu.yaml
