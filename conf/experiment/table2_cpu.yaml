# @package _global_
# Table 2 at a CPU budget (docs/imitation.md, "Results"): one demonstration (the env's shipped
# expert, gac/experts/<env>), every algorithm on the same per-task budget, 10 evaluation points
# of 10 episodes and a final one of 20 (the reported return). The budget per task is at least
# the one at which SAC on the true reward (rl=cpu) reaches 0.9 of the expert (~40k agent steps
# on both tasks, docs/imitation.md) and at most 3x it. The whole protocol is one command:
#   gac-train -m experiment=table2_cpu            # 2 envs x 6 algos x 3 seeds (hydra.sweeper.params)
#   gac-report outputs/multirun/<sweep> out=docs/results/table2_cpu.md
# (override env=..., algo=..., seed=... to run a part of it).
defaults:
  - override /rl: cpu

protocol:                     # recorded with every run (and by gac-report as the protocol)
  name: table2_cpu
  budgets:                    # agent steps per task
    cartpole_swingup: 100000  # SAC on the true reward: 841 (0.9 of 835) at 40k
    ball_in_cup_catch: 80000  # SAC on the true reward: 929 (0.9 of 896) at 40k
    walker_walk: 300000       # SAC on the true reward: 945 at 100k
  default_budget: 100000
  num_demos: 1
  eval_points: 10
  # GAC's reward schedule per task (conf/algo/gac_protocols/table2_cpu.yaml), chosen on seeds 0-1
  # among the measured directions (docs/results/gac_cpu): cartpole holds its return with the reward
  # frozen at 70% of the budget; ball_in_cup collapses with that freeze and holds with the reward lr
  # decayed to 0 at 60%.
  gac_schedule:
    cartpole_swingup: {until: 0.7, decay: constant}
    ball_in_cup_catch: {until: 0.6, decay: linear}

num_steps: ${oc.select:protocol.budgets.${env.name},${protocol.default_budget}}
num_demos: ${protocol.num_demos}
num_threads: 1
rl:
  eval_every_steps: ${steps_of:${num_steps},0.1}
  num_eval_episodes: 10
  num_final_eval_episodes: 20
  q_gradient_check_rollouts: 8   # algo=gac: the Eq. 7 direction against Monte Carlo at each eval
  reward_snapshot_every_steps: ${rl.eval_every_steps}  # the learned reward at each eval (rewards/reward_<step>.pt, gac-transfer reward=<step>)
# algo=gac: conf/algo/gac_protocols/table2_cpu.yaml applies protocol.gac_schedule

hydra:
  sweeper:
    params:
      env: cartpole_swingup,ball_in_cup_catch
      algo: bc,dac,airl,gcl,gac,sac
      seed: 0,1,2
