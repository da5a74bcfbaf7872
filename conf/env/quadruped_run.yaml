# DeepMind Control quadruped run, from states (Table 2 of the paper).
defaults:
  - base/dmc@_here_
  - _self_
name: quadruped_run
domain: quadruped          # dm_control suite domain
task: run              # dm_control suite task
