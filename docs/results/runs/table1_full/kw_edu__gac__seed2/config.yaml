score:
  name: exact
  method: solve
env:
  name: kw_edu
  family: kw
  workspace: gac.workspaces.kw.KWWorkspace
  num_steps: 200
  table: reestimated
  horizon: 50
  sigma: 2.5
  exp_caps: null
  theta_edits:
    nonpec_school.hs_graduate: 2.0748
    nonpec_school.co_graduate: 3.5138
    nonpec_school.returns_to_high_school: 11.6298
    nonpec_school.returns_to_college: 5.346
  num_demos: 100
  free: all
  init_noise: 2.0
  eval_every: 10
algo:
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
    optimizer: lbfgs
    l2: 0.0025
    std_errors: false
    learned:
      num_score_steps: 60
      warmup_steps: 1000
      num_rollouts: 1000
      resample_every: 1
      hidden_dim: 256
      alpha_g: 0.02
      use_target: false
      compare_exact: false
  dmc:
    _target_: gac.algos.gac.GAC
    obs_shape: ???
    action_dim: ???
    demonstrations: ???
    device: cpu
    seed: 2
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
    score:
      name: exact
      method: solve
    score_overrides:
      hidden_dim: 256
      batch_size: 128
      alpha_g: 0.2
      target_update_every: 1
      lr_q_gradient: 0.0003
      num_indicators: 2
    reward_hidden_dim: 64
    reward_hidden_depth: 1
    reward_sigmoid: true
    reward_lr: 0.0001
    reward_update_every_steps: 20
    reward_update_until_step: null
    reward_lr_decay: constant
    warmup_updates: 0
    reward_normalization: none
    expert_batch_size: null
    initial_batch_size: 64
    initial_capacity: 1000
    reward_states: initial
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
  eval_every_steps: 10000
  num_eval_episodes: 10
  num_final_eval_episodes: 20
  log_every_steps: 1000
  checkpoint_every_steps: 10000
  save_replay: true
  q_gradient_check_rollouts: 0
  gac:
    q_gradient_batch_size: 128
    alpha_g: 0.2
    reward_lr: 0.0001
    reward_update_every_steps: 20
    actor_update_every_steps: 1
    init_temperature: 0.1
    lr_q_gradient: 0.0003
    target_update_every: 1
    initial_batch_size: 64
    warmup_updates: 0
    reward_update_until: null
    reward_lr_decay: constant
    reward_normalization: none
logger:
  wandb: false
  console: false
seed: 2
num_steps: 200
device: cpu
num_threads: 1
progress: false
demos: null
num_demos: null
protocol:
  name: table1_full
  horizon: 50
  horizons:
    gac: 50
    mle: 30
    gcl: 50
    msm: 20
  optimizers:
    gac: lbfgs
    mle: lbfgs
    gcl: adam
    msm: least_squares
