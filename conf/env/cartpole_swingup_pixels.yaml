# DeepMind Control cartpole swingup, from pixels (Figure 2 of the paper):
# 84x84x3 frames, 3 stacked, action repeat 2 (the standard visual-control protocol).
defaults:
  - base/dmc_pixels@_here_
  - _self_
name: cartpole_swingup_pixels
domain: cartpole
task: swingup
