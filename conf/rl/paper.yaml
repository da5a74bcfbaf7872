# The paper's settings (pytorch_sac, Yarats & Kostrikov 2020), for GPU runs.
name: paper
hidden_dim: 1024
hidden_depth: 2
batch_size: 1024
lr: 1.0e-4
init_temperature: 0.1
tau: 0.005
target_update_every_steps: 2
actor_update_every_steps: 1
seed_steps: 5000
replay_capacity: 1000000
discount: 0.99
log_std_bounds: [-5.0, 2.0]
