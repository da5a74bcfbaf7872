# DeepMind Control ball_in_cup catch, from states (Table 2 of the paper).
defaults:
  - override /score@_global_.score: learned_${rl}   # score-learning at the rl preset (conf/score/learned_<rl>.yaml): a DMC task has no tabular model (score=exact: an error)
name: ball_in_cup_catch
family: dmc
workspace: gac.workspaces.rl.DMCWorkspace
domain: ball_in_cup          # dm_control suite domain
task: catch              # dm_control suite task
from_pixels: false        # states: obs[D] float32, the observation dict flattened
action_repeat: 1          # agent steps per 1000-step episode = 1000 / action_repeat
num_steps: 1000000        # agent steps to train for (pytorch_sac's budget)
