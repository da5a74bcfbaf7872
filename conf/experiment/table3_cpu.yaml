# @package _global_
# Table 3 at a CPU budget, stage 2 (docs/transfer.md), the powered protocol of issue 28: in the
# nominal walker and each perturbed one, SAC from scratch on each stage-1 run's frozen reward
# (algo=transfer), the source policy as it is (algo=direct: DIRECT), and SAC on the target's true
# reward (algo=sac: the oracle), three seeds, at a budget where the oracle walks on every seed
# (150k agent steps: at 60k it reached 915 / 433 / 484 in the slippery walker and 930 / 376 / 243
# in the stiff one, so a good reward and a budget-starved one looked alike). At least two source
# runs per algorithm (one source says little: GCL's two 300k sources returned 924 and 173). The
# stage-1 run directories go in algo.source:
#   S=outputs/table3/sources
#   gac-train -m experiment=table3_cpu algo=transfer algo.source=$S/<gac run>,$S/<airl run>,$S/<gcl run> hydra.sweep.dir=outputs/table3/transfer
#   gac-train -m experiment=table3_cpu algo=direct algo.source=$S/<gac run> num_steps=1000 hydra.sweep.dir=outputs/table3/transfer/direct
#   gac-train -m experiment=table3_cpu algo=direct algo.source=expert:walker_walk num_steps=1000 hydra.sweep.dir=outputs/table3/transfer/direct_expert
#   gac-train -m experiment=table3_cpu algo=sac hydra.sweep.dir=outputs/table3/transfer/sac
#   gac-report outputs/table3/transfer out=docs/results/table3_cpu.md
# (gac-transfer run=<source> env=<target> experiment=table3_cpu seed=<s> runs one of them; the
# nominal row, env=walker_walk, is experiment=reward_reopt_cpu's test of a reward at the same
# budget.) Each transfer is ~55 min of one core beside a second job: the whole walker table with
# two sources per algorithm is ~60 such runs, several sessions of this machine.
defaults:
  - override /rl: cpu

protocol:
  name: table3_cpu
  source_steps: 300000        # stage 1 (experiment=table3_sources_cpu)
  budgets:                    # agent steps of each transfer, per target env
    walker_walk: 150000       # the nominal row (= experiment=reward_reopt_cpu's walker budget)
    walker_walk_slippery: 150000
    walker_walk_stiff: 150000
  default_budget: 150000
num_steps: ${oc.select:protocol.budgets.${env.name},${protocol.default_budget}}
num_threads: 1
rl:
  eval_every_steps: ${steps_of:${num_steps},0.1}
  num_final_eval_episodes: 20

hydra:
  sweeper:
    params:
      env: walker_walk,walker_walk_slippery,walker_walk_stiff
      seed: 0,1,2
