# @package _global_
# Table 3 as the paper runs it (GPU-sized): rewards learned with rl=paper from ten
# demonstrations on walker_walk and cheetah_run (stage 1), re-optimised by SAC for 1M steps in
# SLIPPERY and STIFF variants of each (stage 2: this file), ten seeds:
#   gac-train -m experiment=table3_sources_cpu rl=paper env=walker_walk,cheetah_run num_steps=1000000 seed=0
#   gac-train -m experiment=table3_paper algo=transfer algo.source=<runs> env=walker_walk_slippery,walker_walk_stiff   (cheetah: cheetah_run_*)
#   gac-train -m experiment=table3_paper algo=sac env=...   and algo=direct num_steps=1000
defaults:
  - override /rl: paper

protocol:
  name: table3_paper
num_steps: 1000000
rl:
  eval_every_steps: 20000
  num_eval_episodes: 5
  num_final_eval_episodes: 20

hydra:
  sweeper:
    params:
      seed: range(10)
