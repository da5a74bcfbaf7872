# Adversarial IRL (Fu et al., 2018) on the shared SAC learner and replay.
name: airl
dmc:                          # DeepMind Control (gac.workspaces.rl.DMCWorkspace)
  _target_: gac.algos.airl.AIRL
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
  reward_hidden_dim: 64       # reward g(x, a): [x, a] -> 64 -> 1 (what transfer reuses)
  reward_hidden_depth: 1
  reward_sigmoid: false       # g is a free-range reward (f = g + gamma h' - h is a logit)
  shaping_hidden_dim: 64      # potential h(x): [x] -> 64 -> 1
  shaping_hidden_depth: 1
  reward_lr: 3.0e-4           # Adam step size of g and h
  reward_update_every_steps: 1
  expert_batch_size: null     # null: the replay batch size
  gradient_penalty: 0.0       # optional WGAN-GP coefficient (AIRL uses none)
