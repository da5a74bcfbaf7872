# SAC preset that trains in minutes on 2 CPU cores.
name: cpu
hidden_dim: 256
hidden_depth: 2
batch_size: 256
lr: 3.0e-4
init_temperature: 0.1
tau: 0.005
target_update_every_steps: 2
actor_update_every_steps: 1
seed_steps: 1000              # uniform random actions before the first update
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
# GAC (algo=gac, conf/algo/gac.yaml) at this preset's budget (~1e4 steps): the authors' reward
# cadence with rates that let the reward move and the Q-gradients converge within it. The paper
# preset has the authors' values.
gac:
  reward_lr: 1.0e-4           # Adam on Eq. 7 ... (the authors' 1e-5 moves theta by <= 4e-3 in 8000 steps)
  reward_update_every_steps: 20   # ... every N_theta = 20 env steps (the authors')
  actor_update_every_steps: 1   # SAC actor step per env step under GAC (the authors'); 4 keeps g_L accurate (docs/imitation.md)
  init_temperature: ${rl.init_temperature}  # SAC's initial temperature under GAC (the authors': 0.01)
  initial_batch_size: 64      # learner x0~ ~ P_0, a0~ ~ pi per reward step (the authors': 1024)
  warmup_updates: 0           # g_psi-only updates before the first reward / SAC step (the authors': 100)
  reward_update_until: null   # freeze r_theta after this many env steps, or this fraction of num_steps if <= 1 (the authors': 2e6 of 8e6)
  reward_lr_decay: constant   # constant | linear: reward lr falls to 0 at reward_update_until
  reward_normalization: none   # none (the authors') | standardize: SAC maximises (r_theta - mu) / sigma, EMA batch statistics (docs/imitation.md)
  learner_starts: episodes    # g_L's x0~: the learner's episode starts (Algorithm 3) | demonstrations: the demos' x0 (a variant)
  reward_optimizer: adam      # adam (the authors') | sgd: the step scales with the Eq. 7 direction (Algorithm 3's)
  sac_reset_every_steps: null # a variant: SAC restarts from fresh weights every k env steps while the reward learns
