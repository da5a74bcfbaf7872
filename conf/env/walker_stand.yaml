# DeepMind Control walker stand, from states (Table 2 of the paper).
defaults:
  - base/dmc@_here_
  - _self_
name: walker_stand
domain: walker          # dm_control suite domain
task: stand              # dm_control suite task
