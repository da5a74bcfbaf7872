# DeepMind Control hopper stand, from states (Table 2 of the paper).
defaults:
  - base/dmc@_here_
  - _self_
name: hopper_stand
domain: hopper          # dm_control suite domain
task: stand              # dm_control suite task
