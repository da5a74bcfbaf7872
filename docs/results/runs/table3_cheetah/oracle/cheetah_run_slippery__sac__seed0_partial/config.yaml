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
  q_update_every_steps: 1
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
  name: cheetah_run_slippery
  domain: cheetah
  task: run
  perturb:
    surface_friction: 0.2
algo:
  dmc:
    obs_shape: ???
    action_dim: ???
    device: cpu
    seed: 0
    hidden_dim: 256
    hidden_depth: 2
    lr: 0.0003
    init_temperature: 0.1
    learn_temperature: true
    tau: 0.005
    target_update_every_steps: 2
    actor_update_every_steps: 1
    discount: 0.99
    log_std_bounds:
    - -5.0
    - 2.0
    augment_pad: 0
    _target_: gac.algos.sac.SAC
  name: sac
rl:
  hidden_depth: 2
  learn_temperature: true
  tau: 0.005
  target_update_every_steps: 2
  actor_update_every_steps: 1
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
  reward_snapshot_every_steps: null
  q_gradient_check_rollouts: 0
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
num_steps: 300000
device: cpu
num_threads: 1
progress: auto
demos: null
num_demos: null
demo_selection: first
protocol:
  name: table3_cpu
  source_steps: 300000
  budgets:
    walker_walk: 150000
    walker_walk_slippery: 150000
    walker_walk_stiff: 150000
  default_budget: 150000
