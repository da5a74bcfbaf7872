score:
  name: exact
  method: solve
env:
  name: kw_edu
  family: kw
  workspace: gac.workspaces.kw.KWWorkspace
  num_steps: 200
  table: reestimated
  horizon: 20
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
  name: msm
  kw:
    _target_: gac.algos.kw.build.msm
    optimizer: least_squares
    evals_per_step: 10
    age_bands:
    - 3
    - 6
    num_boot: 200
    var_floor: 0.0001
    bound: 50.0
    l2: 0.0025
    std_errors: false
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
