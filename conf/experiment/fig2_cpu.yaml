# @package _global_
# Figure 2 at the smallest scale that exercises the whole visual pipeline on CPUs: cartpole
# swingup from pixels (84x84x3, 3 frames, action repeat 2), 1 / 5 / 10 demonstrations of the
# shipped state expert recorded as pixels, the five algorithms, three seeds, 20k agent steps
# with batch 64 (bench/results/pixels.md: a pixel SAC update at batch 256 takes ~5 s on one
# loaded core here, ~1 s at 64; 20k steps are ~6 h of one core per run, 45 runs ~270 core-hours,
# so this is a protocol for a many-core machine, not for a 2-core one):
#   gac-demos expert=cartpole_swingup pixels=true num_episodes=10
#   gac-train -m experiment=fig2_cpu hydra/launcher=parallel
#   gac-report outputs/multirun/<sweep> out=docs/results/fig2_cpu.md
defaults:
  - override /rl: cpu

protocol:
  name: fig2_cpu
  demos_file: outputs/demos/${env.name}_10.pt
  budget: 20000

num_steps: ${protocol.budget}
demos: ${protocol.demos_file}
num_threads: 1
rl:
  batch_size: 64
  seed_steps: 1000
  eval_every_steps: ${steps_of:${num_steps},0.1}
  num_eval_episodes: 5
  num_final_eval_episodes: 20
score:
  batch_size: 32            # GAC's learner + expert rows per Eq. 4 step: this protocol's SAC batch in halves

hydra:
  sweeper:
    params:
      env: cartpole_swingup_pixels
      algo: bc,dac,airl,gcl,gac
      num_demos: 1,5,10
      seed: 0,1,2
