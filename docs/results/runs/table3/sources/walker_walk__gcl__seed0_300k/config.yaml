score:
  name: learned
  hidden_dim: 1024
  hidden_depth: 2
  lr_q_gradient: 0.0003
  lr_score: 0.0003
  alpha_g: 0.005
  target_update_every: 1
  num_q_updates: 1
  batch_size: 256
  use_score_net: false
  num_indicators: 0
  reward_grad: auto
  discount: 0.99
env:
  name: walker_walk
  family: dmc
  workspace: gac.workspaces.rl.DMCWorkspace
  domain: walker
  task: walk
  from_pixels: false
  action_repeat: 1
  num_steps: 1000000
algo:
  name: gcl
  kw:
    _target_: gac.algos.kw.build.gcl
    lr: 0.1
    optimizer: adam
    l2: 0.0
    num_samples: 100
    resample_every: 10
  dmc:
    _target_: gac.algos.gcl.GCL
    obs_shape: ???
    action_dim: ???
    demonstrations: ???
    device: cpu
    seed: 0
    sac:
      hidden_dim: 256
      hidden_depth: 2
      lr: 0.0003
      init_temperature: 0.1
      tau: 0.005
      target_update_every_steps: 2
      actor_update_every_steps: 1
      discount: 0.99
      log_std_bounds:
      - -5.0
      - 2.0
      augment_pad: 0
    reward_hidden_dim: 64
    reward_hidden_depth: 1
    reward_sigmoid: true
    reward_lr: 0.0003
    reward_update_every_steps: 1
    expert_batch_size: null
rl:
  name: cpu
  hidden_dim: 256
  hidden_depth: 2
  batch_size: 256
  lr: 0.0003
  init_temperature: 0.1
  tau: 0.005
  target_update_every_steps: 2
  actor_update_every_steps: 1
  seed_steps: 1000
  replay_capacity: 1000000
  discount: 0.99
  log_std_bounds:
  - -5.0
  - 2.0
  eval_every_steps: 30000
  num_eval_episodes: 10
  num_final_eval_episodes: 20
  log_every_steps: 1000
  checkpoint_every_steps: 10000
  save_replay: true
  q_gradient_check_rollouts: 8
  gac:
    q_gradient_batch_size: 128
    alpha_g: 0.2
    reward_lr: 0.0001
    reward_update_every_steps: 20
    actor_update_every_steps: 1
    init_temperature: 0.01
    lr_q_gradient: 0.0003
    target_update_every: 1
    initial_batch_size: 1024
    warmup_updates: 0
    reward_update_until: 0.7
    reward_lr_decay: constant
    reward_normalization: none
logger:
  wandb: false
  console: false
seed: 0
num_steps: 300000
device: cpu
num_threads: 1
progress: false
demos: expert:walker_walk
num_demos: 10
protocol:
  name: table3_sources_cpu
  num_demos: 10
