score:
  name: learned
  preset: cpu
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
  precision: float32
  reward_grad: auto
  discount: 0.99
  guard:
    factor: 20.0
    patience: 250
    window: 2000
    min_history: 500
env:
  family: dmc
  workspace: gac.workspaces.dmc.DMCWorkspace
  from_pixels: false
  action_repeat: 1
  num_steps: 1000000
  name: walker_walk
  domain: walker
  task: walk
algo:
  dmc:
    obs_shape: ???
    action_dim: ???
    device: cpu
    seed: 0
    sac:
      hidden_dim: 256
      hidden_depth: 2
      lr: 0.0003
      init_temperature: 0.01
      tau: 0.005
      target_update_every_steps: 2
      actor_update_every_steps: 1
      discount: 0.99
      log_std_bounds:
      - -5.0
      - 2.0
      augment_pad: 0
    _target_: gac.algos.gac.GAC
    demonstrations: ???
    score:
      name: learned
      preset: cpu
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
      precision: float32
      reward_grad: auto
      discount: 0.99
      guard:
        factor: 20.0
        patience: 250
        window: 2000
        min_history: 500
    reward_hidden_dim: 64
    reward_hidden_depth: 1
    reward_sigmoid: true
    reward_state_only: false
    reward_lr: 0.0001
    reward_update_every_steps: 20
    reward_update_until: 1.0
    reward_lr_decay: constant
    warmup_updates: 0
    reward_normalization: none
    expert_batch_size: null
    initial_batch_size: 1024
    initial_capacity: 1000
    reward_states: initial
    learner_starts: episodes
    reward_optimizer: adam
    sac_reset_every_steps: 60000
    past_learner_weight: 1.0
    reward_gradient_penalty: 1.0
    sac_reset_clears_replay: false
  name: gac
  tabular:
    lr: 0.1
    optimizer: adam
    l2: 0.0
    form: q_gradient
    std_errors: true
  kw:
    _target_: gac.algos.kw.build.gac
    form: occupancy
    lr: 0.1
    optimizer: adam
    l2: 0.0
    std_errors: true
    learned:
      num_score_steps: 60
      warmup_steps: 1000
      num_rollouts: 1000
      resample_every: 1
      use_target: false
      compare_exact: false
rl:
  hidden_depth: 2
  tau: 0.005
  target_update_every_steps: 2
  actor_update_every_steps: 1
  replay_capacity: 1000000
  discount: 0.99
  log_std_bounds:
  - -5.0
  - 2.0
  eval_every_steps: 15000
  num_eval_episodes: 10
  num_final_eval_episodes: 20
  log_every_steps: 1000
  checkpoint_every_steps: 10000
  save_replay: true
  reward_snapshot_every_steps: 15000
  q_gradient_check_rollouts: 8
  name: cpu
  hidden_dim: 256
  batch_size: 256
  lr: 0.0003
  init_temperature: 0.1
  seed_steps: 1000
logger:
  wandb: false
  console: false
seed: 0
num_steps: 150000
device: cpu
num_threads: 1
progress: auto
demos: expert:walker_walk
num_demos: 10
demo_selection: first
protocol:
  name: table3_sources_cpu
  num_demos: 10
