# DeepMind Control walker walk, from states (Table 2 of the paper).
defaults:
  - base/dmc@_here_
  - _self_
name: walker_walk
domain: walker          # dm_control suite domain
task: walk              # dm_control suite task
