# SAC preset that trains in minutes on 2 CPU cores (the shared keys: conf/rl/base/common.yaml).
defaults:
  - base/common@_here_
  - _self_
name: cpu
hidden_dim: 256
batch_size: 256
lr: 3.0e-4
init_temperature: 0.1
seed_steps: 1000              # uniform random actions before the first update
