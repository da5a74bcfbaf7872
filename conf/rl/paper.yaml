# The paper's settings (pytorch_sac, Yarats & Kostrikov 2020), for GPU runs.
name: paper
hidden_dim: 1024
hidden_depth: 2
batch_size: 1024
lr: 1.0e-4
init_temperature: 0.01          # the authors' (SAC expert and GAC alike)
tau: 0.005
target_update_every_steps: 2
actor_update_every_steps: 1
seed_steps: 5000
replay_capacity: 1000000
discount: 0.99
log_std_bounds: [-5.0, 2.0]
# The RL loop (gac.workspaces.rl.DMCWorkspace), in agent steps.
eval_every_steps: 10000       # deterministic-policy evaluation -> eval/episode_reward
num_eval_episodes: 10
num_final_eval_episodes: 20  # the final evaluation (the reported return): the paper's 20 trajectories
log_every_steps: 1000         # train/* losses and steps/s
checkpoint_every_steps: 10000 # checkpoints/latest.pt at the next episode end
save_replay: true             # store the replay buffer inside latest.pt (exact resume)
q_gradient_check_rollouts: 0  # algo=gac: k > 0 checks the Eq. 7 direction against Monte Carlo on k sampled episodes at each eval
# GAC (algo=gac, conf/algo/gac.yaml) at the paper's budget: the authors' settings.
gac:
  reward_lr: 1.0e-5           # Adam on Eq. 7 (the authors': 1e-5 ...
  reward_update_every_steps: 20   # ... every 20 env steps)
  actor_update_every_steps: 1   # SAC actor step every env step under GAC (the authors')
  init_temperature: ${rl.init_temperature}  # 0.01
  initial_batch_size: 1024    # learner (x0, a ~ pi) samples per reward step
  warmup_updates: 100         # g from step 5001, reward and SAC from 5100
  reward_update_until: 2000000  # stop_reward_update: 2e6 (of 8e6 steps)
  reward_lr_decay: constant
  reward_normalization: none   # the authors': r_theta as it is
  learner_starts: episodes    # g_L's x0~: the learner's episode starts (Algorithm 3) | demonstrations: the demos' x0 (a variant)
  reward_optimizer: adam      # adam (the authors') | sgd: the step scales with the Eq. 7 direction (Algorithm 3's)
  sac_reset_every_steps: null # a variant: SAC restarts from fresh weights every k env steps while the reward learns
