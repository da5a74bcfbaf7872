# What every DeepMind Control env from pixels shares (Figure 2's visual-control protocol):
# 84x84x3 frames, 3 stacked, action repeat 2, random shifts; on top of base/dmc.
defaults:
  - dmc@_here_
  - _self_
from_pixels: true         # obs[9, 84, 84] uint8 (3 stacked RGB frames, channels first)
image_size: 84
frame_stack: 3
action_repeat: 2          # 500 agent steps per episode
augment_pad: 4            # random shifts of up to 4 pixels for the critic, discriminators and rewards (DrQ)
num_steps: 500000         # agent steps (= 1M env frames)
replay_capacity: 100000   # caps rl.replay_capacity: ~21 KB per transition (each frame stored once), 2.1 GB
