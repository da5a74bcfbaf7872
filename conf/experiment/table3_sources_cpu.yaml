# @package _global_
# Table 3 at a CPU budget, stage 1: learn the rewards to transfer. GAC, AIRL and GCL on the
# nominal walker_walk from ten demonstrations of the shipped expert (gac/experts/walker_walk),
# rl=cpu, 300k agent steps (3x SAC's on the true reward: 100k left AIRL's source at 27 and GAC's at
# 79 in the nominal walker, docs/transfer.md), seed 0:
#   gac-train -m experiment=table3_sources_cpu hydra.sweep.dir=outputs/table3/sources
# then stage 2, experiment=table3_cpu, re-optimises each run's reward.pt in the perturbed envs.
defaults:
  - override /rl: cpu

protocol:
  name: table3_sources_cpu
  num_demos: 10               # the paper's Table 3: rewards learned from ten demonstrations
num_steps: 300000
num_demos: ${protocol.num_demos}
num_threads: 1
rl:
  eval_every_steps: ${steps_of:${num_steps},0.1}
  num_final_eval_episodes: 20
  q_gradient_check_rollouts: 8   # algo=gac: the Eq. 7 direction against Monte Carlo at each eval
  reward_snapshot_every_steps: ${rl.eval_every_steps}  # the learned reward at each eval (rewards/reward_<step>.pt, gac-transfer reward=<step>)

hydra:
  sweeper:
    params:
      env: walker_walk
      algo: gac,airl,gcl
      seed: "0"
