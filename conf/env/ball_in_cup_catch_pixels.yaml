# DeepMind Control ball_in_cup catch, from pixels (Figure 2 of the paper):
# 84x84x3 frames, 3 stacked, action repeat 2 (the standard visual-control protocol).
defaults:
  - base/dmc_pixels@_here_
  - _self_
name: ball_in_cup_catch_pixels
domain: ball_in_cup
task: catch
