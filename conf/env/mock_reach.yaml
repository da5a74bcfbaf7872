# A tiny pure-numpy stand-in for a DMC task (gac.envs.mock.ReachEnv), for fast tests:
# move a point on [-1, 1] to a random goal; 50-step episodes ending by time limit.
defaults:
  - override /score@_global_.score: learned_${rl}   # score-learning at the rl preset (conf/score/learned_<rl>.yaml): a DMC task has no tabular model (score=exact: an error)
name: mock_reach
family: dmc
workspace: gac.workspaces.rl.DMCWorkspace
domain: mock
task: reach
from_pixels: false
action_repeat: 1
num_steps: 3000
