# DeepMind Control cartpole swingup, from states (Table 2 of the paper).
defaults:
  - base/dmc@_here_
  - _self_
name: cartpole_swingup
domain: cartpole          # dm_control suite domain
task: swingup              # dm_control suite task
