# Score-learning on DMC at the cpu preset: the DMC env configs pick score=learned_${rl}, so these
# are GAC's Q-gradient settings under rl=cpu (set them here or as score.<key>=... : one path).
defaults:
  - learned
  - _self_
preset: cpu               # which rl preset these values are for (gac.settings.validation refuses the generic one on DMC)
hidden_dim: 256           # g_psi as wide as SAC's critic at this preset
batch_size: 128           # learner rows (the replay batch's first) + as many expert rows per Eq. 4 step: SAC's batch in halves
alpha_g: 0.2              # target mixing; 0.005 propagates only ~35 steps of horizon in 7000 updates (docs/imitation.md)
target_update_every: 1    # mix alpha_g every Eq. 4 step
lr_q_gradient: 3.0e-4     # Adam step size of g_psi
num_indicators: 2         # one g_psi with a learner/expert input (the authors'); 0: two networks
