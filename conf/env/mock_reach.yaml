# A tiny pure-numpy stand-in for a DMC task (gac.envs.mock.ReachEnv), for fast tests:
# move a point on [-1, 1] to a random goal; 50-step episodes ending by time limit.
defaults:
  - base/dmc@_here_
  - _self_
name: mock_reach
domain: mock
task: reach
num_steps: 3000
