# @package _global_
# Figure 2 as the paper runs it (GPU-sized): visual control from three stacked 84x84x3 frames
# with action repeat 2 (conf/env/<task>_pixels.yaml), rl=paper, 1 / 5 / 10 demonstrations,
# ten seeds, the final return the mean of 20 evaluation episodes:
#   for t in cartpole_swingup ball_in_cup_catch walker_walk; do   # the shipped state experts
#     gac-demos expert=$t pixels=true num_episodes=10             # -> outputs/demos/<t>_pixels_10.pt
#   done
#   gac-train -m experiment=fig2_paper device=cuda
#   gac-report outputs/multirun/<sweep> out=docs/results/fig2_paper.md   # demos_<env>.png: return vs k
# Other tasks need a state expert first (gac-train env=<task> algo=sac, then
# gac-demos run=<it> pixels=true out=outputs/demos/<task>_pixels_10.pt).
defaults:
  - override /rl: paper

protocol:
  name: fig2_paper
  demos_file: outputs/demos/${env.name}_10.pt   # 10 pixel episodes of the state expert
  seeds: 10

demos: ${protocol.demos_file}
rl:
  eval_every_steps: 20000
  num_eval_episodes: 5
  num_final_eval_episodes: 20

hydra:
  sweeper:
    params:
      env: cartpole_swingup_pixels,ball_in_cup_catch_pixels,walker_walk_pixels
      algo: bc,dac,airl,gcl,gac
      num_demos: 1,5,10
      seed: range(10)
