# DeepMind Control walker walk, from states, STIFF WALKER (reward transfer, Table 3 of the paper):
# "roughly 150% more friction on the robot's joints". Train, eval and demo envs are all perturbed (same make_env).
defaults:
  - base/dmc@_here_
  - _self_
name: walker_walk_stiff
domain: walker          # dm_control suite domain
task: walk              # dm_control suite task
perturb:                  # multiplicative factors on the MuJoCo model (gac.envs.perturb)
  joint_friction: 2.5      # +150%: friction of the robot joints x2.5; dm_control has no Coulomb joint
                           # friction (dof_frictionloss 0), so it acts through the viscous dof_damping
                           # of the 6 leg hinges: 0.1 -> 0.25 (root dofs untouched)
