# Discriminator Actor-Critic (Kostrikov et al., 2019) on the shared SAC learner and replay.
name: dac
dmc:                          # DeepMind Control (gac.workspaces.rl.DMCWorkspace)
  _target_: gac.algos.dac.DAC
  obs_shape: ???              # filled at runtime from the env: (D,) states, (C, H, W) pixels
  action_dim: ???             # filled at runtime from the env
  demonstrations: ???         # the Workspace passes the loaded demos=<file> (num_demos=<k>)
  device: ${device}
  seed: ${seed}
  sac:                        # the shared SAC learner (gac.algos.sac.SAC), from the rl preset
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
  reward_hidden_dim: 64       # discriminator d(x, a): [x, a] -> 64 -> 1, linear output
  reward_hidden_depth: 1
  reward_lr: 3.0e-4           # Adam step size of the discriminator
  reward_update_every_steps: 1  # one discriminator step per env step
  expert_batch_size: null     # demonstration transitions per step (null: the replay batch size)
  gradient_penalty: 10.0      # WGAN-GP coefficient on (x, a) interpolates (DAC Sec. 4.3)
