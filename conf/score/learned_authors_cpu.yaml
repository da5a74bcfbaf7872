# Score-learning on DMC at rl=authors_cpu: the authors' Q-gradient rates (irl_grad_lr 1e-4,
# irl_grad_tau 0.005 every 2 updates) at rl=cpu's width and rows.
defaults:
  - learned
  - _self_
preset: authors_cpu
hidden_dim: 256           # g_psi as wide as SAC's critic at this preset
batch_size: 128           # learner + as many expert rows per Eq. 4 step: SAC's batch in halves
alpha_g: 0.005            # the authors' target mixing ...
target_update_every: 2    # ... every 2 Eq. 4 steps (a lag of ~400 steps)
lr_q_gradient: 1.0e-4     # the authors' Adam step size of g_psi
num_indicators: 2         # one g_psi with a learner/expert input (the authors')
