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
log_every_steps: 1000         # train/* losses and steps/s
checkpoint_every_steps: 10000 # checkpoints/latest.pt at the next episode end
save_replay: true             # store the replay buffer inside latest.pt (exact resume)
