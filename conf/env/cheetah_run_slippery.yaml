# DeepMind Control cheetah run, from states, SLIPPERY CHEETAH (reward transfer, Table 3 of the paper):
# "about 80% less friction on the walking surface". Train, eval and demo envs are all perturbed (same make_env).
defaults:
  - override /score@_global_.score: learned_${rl}   # score-learning at the rl preset (conf/score/learned_<rl>.yaml): a DMC task has no tabular model (score=exact: an error)
name: cheetah_run_slippery
family: dmc
workspace: gac.workspaces.rl.DMCWorkspace
domain: cheetah          # dm_control suite domain
task: run              # dm_control suite task
from_pixels: false        # states: obs[D] float32, the observation dict flattened
action_repeat: 1          # agent steps per 1000-step episode = 1000 / action_repeat
num_steps: 1000000        # agent steps to train for (pytorch_sac's budget)
perturb:                  # multiplicative factors on the MuJoCo model (gac.envs.perturb)
  surface_friction: 0.2    # -80%: sliding friction of the floor geom x0.2 (the floor also gets contact
                           # priority, so floor contacts use its friction, not max(floor, robot)):
                           # ground contact friction 1.0 -> 0.2
