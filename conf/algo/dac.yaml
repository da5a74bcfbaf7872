# Discriminator Actor-Critic (Kostrikov et al., 2019) on the shared SAC learner and replay.
defaults:
  - base/dmc_agent@dmc      # obs_shape, action_dim, device, seed
  - base/sac_learner@dmc.sac  # the shared SAC learner, sized by the rl preset
  - _self_
name: dac
dmc:                          # DeepMind Control (gac.workspaces.dmc.DMCWorkspace)
  _target_: gac.algos.dac.DAC
  demonstrations: ???         # the Workspace passes the loaded demos=<file> (num_demos=<k>)
  reward_hidden_dim: 64       # discriminator d(x, a): [x, a] -> 64 -> 1, linear output
  reward_hidden_depth: 1
  reward_lr: 3.0e-4           # Adam step size of the discriminator
  reward_update_every_steps: 1  # one discriminator step per env step
  expert_batch_size: null     # demonstration transitions per step (null: the replay batch size)
  gradient_penalty: 10.0      # WGAN-GP coefficient on (x, a) interpolates (DAC Sec. 4.3)
