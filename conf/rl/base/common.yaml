# What the rl presets (cpu, paper) share: SAC's constants, the RL loop's cadences and GAC's
# options that are not budget-bound. A preset composes this and sets only its own values
# (network widths, batch, rates, seed steps, GAC's rates and schedule).
hidden_depth: 2
tau: 0.005
target_update_every_steps: 2
actor_update_every_steps: 1
replay_capacity: 1000000
discount: 0.99
log_std_bounds: [-5.0, 2.0]
# The RL loop (gac.workspaces.rl.DMCWorkspace), in agent steps.
eval_every_steps: 10000       # deterministic-policy evaluation -> eval/episode_reward
num_eval_episodes: 10
num_final_eval_episodes: 20  # the final evaluation (the reported return): the paper's 20 trajectories
log_every_steps: 1000         # train/* losses and steps/s
checkpoint_every_steps: 10000 # checkpoints/latest.pt at the next episode end
save_replay: true             # store the replay buffer inside latest.pt (exact resume)
reward_snapshot_every_steps: null  # k: an imitation run also saves its reward every k steps as rewards/reward_<step>.pt (gac-transfer reward=<step>)
q_gradient_check_rollouts: 0  # algo=gac: k > 0 checks the Eq. 7 direction against Monte Carlo on k sampled episodes at each eval
# GAC (algo=gac, conf/algo/gac.yaml): the options both presets share (the authors' values)
gac:
  reward_update_every_steps: 20   # N_theta: a reward step every 20 env steps (the authors')
  actor_update_every_steps: 1   # SAC actor step per env step under GAC (the authors'); 4 keeps g_L accurate (docs/imitation.md)
  init_temperature: ${rl.init_temperature}  # SAC's initial temperature under GAC (the authors': 0.01)
  reward_lr_decay: constant   # constant | linear: reward lr falls to 0 at reward_update_until
  reward_normalization: none   # none (the authors') | standardize: SAC maximises (r_theta - mu) / sigma, EMA batch statistics (docs/imitation.md)
  learner_starts: episodes    # g_L's x0~: the learner's episode starts (Algorithm 3) | demonstrations: the demos' x0 (a variant)
  reward_optimizer: adam      # adam (the authors') | sgd: the step scales with the Eq. 7 direction (Algorithm 3's)
  sac_reset_every_steps: null # a variant: SAC restarts from fresh weights every k env steps while the reward learns
  sac_reset_clears_replay: false  # with it: each restart also empties the replay (a from-scratch learner, as a re-optimisation)
  past_learner_weight: 0.0     # 0 (the paper) | lambda > 0: the reward also pushed down on every past learner transition (the replay), up on the demonstrations (a variant)
  reward_state_only: false    # false: r_theta(x, a) (the authors') | true: r_theta(x), a reward of the state alone (a variant)
