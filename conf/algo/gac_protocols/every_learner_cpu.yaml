# GAC's part of experiment=every_learner_cpu, merged into algo.dmc (docs/transfer.md).
reward_update_until: 1.0      # the reward learns to the end of the budget
sac_reset_every_steps: 60000  # a fresh SAC at 60k and 120k; the reward, g_psi and the replay kept
past_learner_weight: 1.0      # Eq. 7 plus (E_demos - E_replay)[grad r] / (1 - gamma): every past learner
