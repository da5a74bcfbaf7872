# The paper's settings (pytorch_sac, Yarats & Kostrikov 2020), for GPU runs (the shared keys:
# conf/rl/base/common.yaml).
defaults:
  - base/common@_here_
  - _self_
name: paper
hidden_dim: 1024
batch_size: 1024
lr: 1.0e-4
init_temperature: 0.01          # the authors' (SAC expert and GAC alike)
seed_steps: 5000
