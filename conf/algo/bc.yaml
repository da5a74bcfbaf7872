# Behavioural cloning (Pomerleau, 1991): maximum likelihood of the demonstrations' actions.
defaults:
  - base/dmc_agent@dmc      # obs_shape, action_dim, device, seed
  - _self_
name: bc
dmc:                          # DeepMind Control (gac.workspaces.dmc.DMCWorkspace)
  _target_: gac.algos.bc.BC
  demonstrations: ???         # the Workspace passes the loaded demos=<file> (num_demos=<k>)
  hidden_dim: ${rl.hidden_dim}   # the actor: SAC's, sized by the rl preset
  hidden_depth: ${rl.hidden_depth}
  log_std_bounds: ${rl.log_std_bounds}
  lr: ${rl.lr}
  batch_size: ${rl.batch_size}   # demonstration transitions per gradient step
  augment_pad: ${oc.select:env.augment_pad,0}  # random-shift pixel demonstrations by up to N (pixel envs: 4); 0 from states
