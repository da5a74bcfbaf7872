# @package _global_
# The test of a learned reward (issue 28): a fresh SAC re-optimises a run's frozen reward.pt
# from scratch in the run's *own* env, and its true return is compared with the source run's
# (gac-report's "Reward quality" table: the source's return, the re-optimised return, their
# ratio, and the reward's correlation with the true one on the demonstrations and on the
# re-optimised policy's replay). SAC on the true reward at the same budget is the oracle:
#   gac-transfer run=<gac|gcl|airl run> experiment=reward_reopt_cpu seed=0       # one seed
#   gac-train -m experiment=reward_reopt_cpu algo=transfer algo.source=<run> env=<its env> \
#       hydra.sweep.dir=outputs/reopt/<name>                                     # seeds 0-2
#   gac-train -m experiment=reward_reopt_cpu algo=sac env=<env> hydra.sweep.dir=outputs/reopt/sac
#   gac-report outputs/reopt out=docs/results/reward_reopt_cpu.md
# Budgets: where SAC on the true reward (rl=cpu) reaches 0.9 of the expert (cartpole_swingup:
# 841 at 40k; ball_in_cup_catch: 929 at 40k on seed 0, docs/imitation.md; walker_walk: ~945 at
# 100k, docs/transfer.md) with margin, so that a good reward is not budget-starved.
defaults:
  - override /rl: cpu

protocol:
  name: reward_reopt_cpu
  budgets:                    # agent steps of the re-optimisation, per env
    cartpole_swingup: 50000
    ball_in_cup_catch: 80000
    walker_walk: 150000
  default_budget: 150000

num_steps: ${oc.select:protocol.budgets.${env.name},${protocol.default_budget}}
num_threads: 1
rl:
  eval_every_steps: ${steps_of:${num_steps},0.1}
  num_final_eval_episodes: 20

hydra:
  sweeper:
    params:
      seed: 0,1,2
