# DeepMind Control cheetah run, from states (Table 2 of the paper).
defaults:
  - base/dmc@_here_
  - _self_
name: cheetah_run
domain: cheetah          # dm_control suite domain
task: run              # dm_control suite task
