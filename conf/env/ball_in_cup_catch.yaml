# DeepMind Control ball_in_cup catch, from states (Table 2 of the paper).
defaults:
  - base/dmc@_here_
  - _self_
name: ball_in_cup_catch
domain: ball_in_cup          # dm_control suite domain
task: catch              # dm_control suite task
