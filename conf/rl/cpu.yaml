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
seed_steps: 1000
replay_capacity: 1000000
discount: 0.99
log_std_bounds: [-5.0, 2.0]
