# Score-learning on DMC at the paper preset (rl=paper, the authors' GAC settings): the DMC env
# configs pick score=learned_${rl}.
defaults:
  - learned
  - _self_
preset: paper               # which rl preset these values are for (gac.settings.validation refuses the generic one on DMC)
hidden_dim: 1024          # the authors' g_psi, as wide as their critic
batch_size: 512           # learner + expert rows per Eq. 4 step: the authors' 1024-row SAC batch in halves
alpha_g: 0.005            # the authors' irl_grad_tau
target_update_every: 2    # ... mixed every 2 Eq. 4 steps (the authors')
lr_q_gradient: 1.0e-4     # the authors' irl_grad_lr
num_indicators: 2         # one g_psi with a learner/expert input (the authors')
