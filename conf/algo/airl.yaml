# Adversarial IRL (Fu et al., 2018) on the shared SAC learner and replay.
defaults:
  - base/dmc_agent@dmc      # obs_shape, action_dim, device, seed
  - base/sac_learner@dmc.sac  # the shared SAC learner, sized by the rl preset
  - _self_
name: airl
dmc:                          # DeepMind Control (gac.workspaces.dmc.DMCWorkspace)
  _target_: gac.algos.airl.AIRL
  demonstrations: ???         # the Workspace passes the loaded demos=<file> (num_demos=<k>)
  reward_hidden_dim: 64       # reward g(x, a): [x, a] -> 64 -> 1 (what transfer reuses)
  reward_hidden_depth: 1
  reward_sigmoid: false       # g is a free-range reward (f = g + gamma h' - h is a logit)
  reward_state_only: false    # true: the reward reads the state alone (as algo=gac's algo.dmc.reward_state_only)
  shaping_hidden_dim: 64      # potential h(x): [x] -> 64 -> 1
  shaping_hidden_depth: 1
  reward_lr: 3.0e-4           # Adam step size of g and h
  reward_update_every_steps: 1
  expert_batch_size: null     # null: the replay batch size
  gradient_penalty: 0.0       # optional WGAN-GP coefficient (AIRL uses none)
