# The shared SAC learner (gac.algos.sac.SAC) as every DMC algorithm builds it: one place, sized
# and paced by the rl preset (rl.*). Composed into algo=sac's `dmc` and into the `dmc.sac` of
# the algorithms on SAC (dac, airl, gcl, gac, transfer); an algorithm's own file changes a key
# only where it differs (gac: its temperature and actor cadence, algo.dmc.sac.*; transfer: the source's
# temperature).
hidden_dim: ${rl.hidden_dim}
hidden_depth: ${rl.hidden_depth}
lr: ${rl.lr}
init_temperature: ${rl.init_temperature}
learn_temperature: ${rl.learn_temperature}
tau: ${rl.tau}
target_update_every_steps: ${rl.target_update_every_steps}
actor_update_every_steps: ${rl.actor_update_every_steps}
discount: ${rl.discount}
log_std_bounds: ${rl.log_std_bounds}
augment_pad: ${oc.select:env.augment_pad,0}  # random-shift pixels by up to N (pixel envs: 4, DrQ); 0 from states
