# What every DeepMind Control env config shares (an env config starts `defaults: [base/dmc@_here_, _self_]`):
# the family, its Workspace, and score-learning at the rl preset (conf/score/learned_<rl>.yaml;
# a DMC task has no tabular model, so score=exact is an error there).
defaults:
  - override /score@_global_.score: learned_${rl}
family: dmc
workspace: gac.workspaces.dmc.DMCWorkspace
from_pixels: false        # states: obs[D] float32, the observation dict flattened
action_repeat: 1          # agent steps per 1000-step episode = 1000 / action_repeat
num_steps: 1000000        # agent steps to train for (pytorch_sac's budget)
