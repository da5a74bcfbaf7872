# Soft Actor-Critic on the environment's true reward: trains the experts.
# Each environment family reads its own section.
defaults:
  - base/dmc_agent@dmc      # obs_shape, action_dim, device, seed
  - base/sac_learner@dmc      # the shared SAC learner, sized by the rl preset
  - _self_
name: sac
dmc:                          # DeepMind Control (gac.workspaces.dmc.DMCWorkspace)
  _target_: gac.algos.sac.SAC
