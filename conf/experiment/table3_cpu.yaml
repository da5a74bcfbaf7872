# @package _global_
# Table 3 at a CPU budget, stage 2 (docs/transfer.md): in each perturbed walker, SAC from
# scratch for 60k agent steps on each stage-1 run's frozen reward (algo=transfer), the source
# policy as it is (algo=direct: DIRECT), and SAC on the target's true reward (algo=sac: the
# oracle), three seeds. The stage-1 run directories go in algo.source:
#   S=outputs/table3/sources
#   gac-train -m experiment=table3_cpu algo=transfer algo.source=$S/<gac run>,$S/<airl run>,$S/<gcl run> hydra.sweep.dir=outputs/table3/transfer
#   gac-train -m experiment=table3_cpu algo=direct algo.source=$S/<gac run> num_steps=1000 hydra.sweep.dir=outputs/table3/transfer/direct
#   gac-train -m experiment=table3_cpu algo=direct algo.source=expert:walker_walk num_steps=1000 hydra.sweep.dir=outputs/table3/transfer/direct_expert
#   gac-train -m experiment=table3_cpu algo=sac hydra.sweep.dir=outputs/table3/transfer/sac
#   gac-report outputs/table3/transfer out=docs/results/table3_cpu.md
# (gac-transfer run=<source> env=<target> [mode=direct] runs one of them.) Stage 2 alone fits in
# about four hours of a 2-core machine at two jobs of one thread; stage 1 at 300k steps takes
# about three more (GAC's source ~3 h, beside AIRL's and GCL's).
defaults:
  - override /rl: cpu

protocol:
  name: table3_cpu
  source_steps: 300000        # stage 1 (experiment=table3_sources_cpu)
num_steps: 60000
progress: false
num_threads: 1
rl:
  eval_every_steps: ${steps_of:${num_steps},0.1}
  num_final_eval_episodes: 20

hydra:
  sweeper:
    params:
      env: walker_walk_slippery,walker_walk_stiff
      seed: 0,1,2
