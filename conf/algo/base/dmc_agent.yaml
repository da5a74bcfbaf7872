# What every DMC agent's constructor takes besides its own settings (gac.workspaces.dmc.DMCWorkspace
# fills the ??? from the env): composed into each algo's `dmc` section.
obs_shape: ???              # filled at runtime from the env: (D,) states, (C, H, W) pixels
action_dim: ???             # filled at runtime from the env
device: ${device}
seed: ${seed}
