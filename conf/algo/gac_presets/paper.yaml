# GAC on DMC at rl=paper (GPU budgets): the authors' settings (ermongroup/gac config/agent/gac.yaml),
# merged into algo.dmc by conf/algo/gac.yaml.
reward_lr: 1.0e-5           # Adam on Eq. 7 every 20 env steps (the authors')
initial_batch_size: 1024    # learner (x0, a ~ pi) samples per reward step
warmup_updates: 100         # g from step 5001, reward and SAC from 5100
reward_update_until: 0.25   # the authors' stop_reward_update 2e6 of num_train_steps 8e6: a quarter of the
                            # budget (an absolute 2e6 never froze a 1M-step run)
sac:
  init_temperature: 0.01    # the authors'
