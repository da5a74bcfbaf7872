# DeepMind Control fish swim, from states (Table 2 of the paper).
defaults:
  - base/dmc@_here_
  - _self_
name: fish_swim
domain: fish          # dm_control suite domain
task: swim              # dm_control suite task
