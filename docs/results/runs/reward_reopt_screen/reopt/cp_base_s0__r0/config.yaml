score:
  name: learned
  hidden_dim: 256
  hidden_depth: 2
  lr_q_gradient: 0.0003
  lr_score: 0.0003
  alpha_g: 0.2
  target_update_every: 1
  num_q_updates: 1
  batch_size: 128
  use_score_net: false
  num_indicators: 2
  reward_grad: auto
  discount: 0.99
env:
  family: dmc
  workspace: gac.workspaces.rl.DMCWorkspace
  from_pixels: false
  action_repeat: 1
  num_steps: 1000000
  name: cartpole_swingup
  domain: cartpole
  task: swingup
algo:
  name: transfer
  source: outputs/r28/cp_base_s0
  dmc:
    _target_: gac.algos.transfer.FrozenRewardSAC
    obs_shape: ???
    action_dim: ???
    source: outputs/r28/cp_base_s0
    device: cpu
    seed: 0
    sac:
      hidden_dim: 256
      hidden_depth: 2
      lr: 0.0003
      init_temperature: null
      tau: 0.005
      target_update_every_steps: 2
      actor_update_every_steps: 1
      discount: 0.99
      log_std_bounds:
      - -5.0
      - 2.0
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
  eval_every_steps: 5000
  num_eval_episodes: 10
  num_final_eval_episodes: 20
  log_every_steps: 1000
  checkpoint_every_steps: 10000
  save_replay: true
  q_gradient_check_rollouts: 0
  gac:
    reward_lr: 0.0001
    reward_update_every_steps: 20
    actor_update_every_steps: 1
    init_temperature: 0.1
    initial_batch_size: 64
    warmup_updates: 0
    reward_update_until: null
    reward_lr_decay: constant
    reward_normalization: none
    learner_starts: episodes
    reward_optimizer: adam
    sac_reset_every_steps: null
logger:
  wandb: false
  console: false
seed: 0
num_steps: 50000
device: cpu
num_threads: 1
progress: false
demos: null
num_demos: null
protocol:
  name: reward_reopt_cpu
  budgets:
    cartpole_swingup: 50000
    ball_in_cup_catch: 80000
    walker_walk: 150000
  default_budget: 150000
