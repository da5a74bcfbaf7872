# DeepMind Control finger spin, from states (Table 2 of the paper).
defaults:
  - base/dmc@_here_
  - _self_
name: finger_spin
domain: finger          # dm_control suite domain
task: spin              # dm_control suite task
