# @package _global_
# Table 2 at a CPU budget (docs/imitation.md, "Results"): one demonstration, 8000 agent steps,
# 5 evaluation episodes every 4000 steps; expects outputs/demos/<env>_10.pt (gac-demos).
#   gac-train -m experiment=table2_cpu env=cartpole_swingup,ball_in_cup_catch \
#       algo=bc,dac,airl,gcl,gac,sac seed=0,1,2
#   gac-report outputs/multirun/<timestamp>
defaults:
  - override /score: learned   # GAC's Q-gradients by score-learning (unused by the others)
  - override /rl: cpu

num_steps: 8000
demos: outputs/demos/${env.name}_10.pt
num_demos: 1
progress: false
num_threads: 1
rl:
  eval_every_steps: 4000
  num_eval_episodes: 5
