# @package _global_
# Table 2 as the paper runs it (GPU-sized): rl=paper (pytorch_sac at 1024 x 2, batch 1024, and
# the authors' GAC settings: conf/algo/gac_presets/paper.yaml), one demonstration, ten seeds, the
# final return the mean of 20 evaluation episodes, on the nine DMC tasks:
#   gac-train -m experiment=table2_paper device=cuda
#   gac-report outputs/multirun/<sweep>
# Demonstrations: the env's shipped expert where there is one (cartpole_swingup,
# ball_in_cup_catch, walker_walk), else pass demos=<file> from your own expert
# (gac-train env=<task> algo=sac rl=paper, then gac-demos run=<it> num_episodes=10).
defaults:
  - override /rl: paper

protocol:
  name: table2_paper
  num_demos: 1
  seeds: 10

num_demos: ${protocol.num_demos}
rl:
  eval_every_steps: 20000       # the authors' eval_frequency
  num_eval_episodes: 5          # ... and num_eval_episodes
  num_final_eval_episodes: 20   # the reported return: twenty trajectories of the final policy

hydra:
  sweeper:
    params:
      env: cartpole_swingup,ball_in_cup_catch,finger_spin,fish_swim,hopper_stand,walker_stand,walker_walk,cheetah_run,quadruped_run
      algo: bc,dac,airl,gcl,gac
      seed: range(10)
