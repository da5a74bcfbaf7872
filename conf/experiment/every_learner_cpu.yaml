# @package _global_
# The best-known walker reward source here (issue 39; docs/transfer.md "The mean of the source's
# reward snapshots re-teaches"): Algorithm 3 at rl=cpu on ten demonstrations, 150k agent steps,
# with two variants beyond the paper (conf/algo/gac_protocols/every_learner_cpu.yaml): Eq. 7 plus
# negatives from every past learner (past_learner_weight 1) and a fresh SAC every 60k (the reward,
# g_psi and the replay kept); the reward learns to the end and is saved at every evaluation.
# The reward to hand on is the mean of those snapshots, not the final one:
#   gac-train experiment=every_learner_cpu env=walker_walk algo=gac seed=0 \
#       hydra.run.dir=outputs/every_learner/walker_s0              # ~1 h on one core here
#   gac-transfer run=outputs/every_learner/walker_s0 algo.dmc.reward_snapshots=mean \
#       experiment=reward_reopt_cpu seed=0                          # its test: SAC from scratch
defaults:
  - override /rl: cpu

protocol:
  name: every_learner_cpu
  num_demos: 10
num_steps: 150000
num_demos: ${protocol.num_demos}
num_threads: 1
rl:
  eval_every_steps: ${steps_of:${num_steps},0.1}
  num_final_eval_episodes: 20
  q_gradient_check_rollouts: 8
  reward_snapshot_every_steps: ${rl.eval_every_steps}  # the ten rewards whose mean is handed on
