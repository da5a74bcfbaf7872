# DeepMind Control cheetah run, from states, STIFF CHEETAH (reward transfer, Table 3 of the paper):
# "roughly 150% more friction on the robot's joints". Train, eval and demo envs are all perturbed (same make_env).
defaults:
  - override /score@_global_.score: learned_${rl}   # score-learning at the rl preset (conf/score/learned_<rl>.yaml): a DMC task has no tabular model (score=exact: an error)
name: cheetah_run_stiff
family: dmc
workspace: gac.workspaces.rl.DMCWorkspace
domain: cheetah          # dm_control suite domain
task: run              # dm_control suite task
from_pixels: false        # states: obs[D] float32, the observation dict flattened
action_repeat: 1          # agent steps per 1000-step episode = 1000 / action_repeat
num_steps: 1000000        # agent steps to train for (pytorch_sac's budget)
perturb:                  # multiplicative factors on the MuJoCo model (gac.envs.perturb)
  joint_friction: 2.5      # +150%: friction of the robot joints x2.5; dm_control has no Coulomb joint
                           # friction (dof_frictionloss 0), so it acts through the viscous dof_damping
                           # of the 6 leg hinges: 6/4.5/3/4.5/3/1.5 -> 15/11.25/7.5/11.25/7.5/3.75
