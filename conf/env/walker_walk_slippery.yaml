# DeepMind Control walker walk, from states, SLIPPERY WALKER (reward transfer, Table 3 of the paper):
# "about 80% less friction on the walking surface". Train, eval and demo envs are all perturbed (same make_env).
defaults:
  - base/dmc@_here_
  - _self_
name: walker_walk_slippery
domain: walker          # dm_control suite domain
task: walk              # dm_control suite task
perturb:                  # multiplicative factors on the MuJoCo model (gac.envs.perturb)
  surface_friction: 0.2    # -80%: sliding friction of the floor geom x0.2 (the floor also gets contact
                           # priority, so floor contacts use its friction, not max(floor, robot)):
                           # floor contact friction 0.7 -> 0.14
