# Soft Actor-Critic on the environment's true reward: trains the experts.
# Each environment family reads its own section.
name: sac
dmc:                          # DeepMind Control (gac.workspaces.rl.DMCWorkspace)
  _target_: gac.algos.sac.SAC
  obs_shape: ???              # filled at runtime from the env: (D,) states, (C, H, W) pixels
  action_dim: ???             # filled at runtime from the env
  hidden_dim: ${rl.hidden_dim}
  hidden_depth: ${rl.hidden_depth}
  lr: ${rl.lr}
  init_temperature: ${rl.init_temperature}
  tau: ${rl.tau}
  target_update_every_steps: ${rl.target_update_every_steps}
  actor_update_every_steps: ${rl.actor_update_every_steps}
  discount: ${rl.discount}
  log_std_bounds: ${rl.log_std_bounds}
  augment_pad: ${oc.select:env.augment_pad,0}  # random-shift pixels by up to N (pixel envs: 4, DrQ); 0 from states
  device: ${device}
  seed: ${seed}
