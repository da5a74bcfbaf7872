# Gradient Actor-Critic (Algorithm 3): MaxEnt IRL along the Q-gradient difference of Theorem 2.
# Each environment family reads its own section; `score=` picks exact or learned Q-gradients.
# On DMC every GAC option is algo.dmc.<key> (one path, declared below); the values that depend on
# the budget come from the rl preset's file in gac_presets/ and an experiment's GAC part from
# gac_protocols/<experiment>.yaml, both merged over these. Types and ranges of algo.dmc.*:
# gac.settings.schema.GACDMCSchema.
defaults:
  - base/dmc_agent@dmc      # obs_shape, action_dim, device, seed
  - base/sac_learner@dmc.sac  # the shared SAC learner, sized by the rl preset
  - _self_
  - gac_presets@dmc: ${rl}  # the budget-bound rates of the rl preset (cpu | paper | authors_cpu)
  - optional gac_protocols@dmc: ${experiment}  # an experiment's GAC settings, when it has any
name: gac
tabular:                  # gridworld and other tabular MDPs (gac.tabular.irl)
  lr: 0.1                 # step size of gradient ascent on the discounted log-likelihood
  optimizer: adam         # adam | sgd
  l2: 0.0                 # optional ridge penalty on theta
  form: q_gradient        # q_gradient (Eq. 7) | occupancy (Eq. 8): the same gradient, two routes
  std_errors: true        # sandwich standard errors in theta.json (gac.tabular.inference)
kw:                       # Keane-Wolpin (gac.algos.kw.estimators): Theorem 2, exact gradients
  _target_: gac.algos.kw.build.gac   # the estimator's builder (gac/algos/kw/build.py)
  form: occupancy         # occupancy (Eq. 8, one forward pass; default, faster) | q_gradient (Eq. 7 with exact Q-gradients)
  lr: 0.1                 # Adam step size on u = (theta - theta_init) / scale
  optimizer: adam         # adam | lbfgs
  l2: 0.0                 # ridge on u (a prior toward theta_init)
  std_errors: true        # score=exact: sandwich standard errors of the discounted-likelihood
                          # estimate in theta.json (Hessian by 2 x 63 gradient passes; l2 = 0)
  learned:                # score=learned_kw (gac.algos.kw.learned): g_E, g_L learned by Eq. 4;
                          # network sizes, lr, alpha_g, batch_size: the score group's, only there
    num_score_steps: 60   # N_theta: Eq. 4 steps (one on g_E, one on g_L) per reward step (Table 1:
                          # 60 beats 20 on both envs, docs/kw.md)
    warmup_steps: 1000    # extra Eq. 4 steps before the first reward step
    num_rollouts: 1000    # learner agents simulated from the soft-optimal pi_theta (the RL step)
    resample_every: 1     # reward steps between fresh learner rollouts
    use_target: false     # true: Eq. 7 from the target networks bar g_psi (less noise)
    compare_exact: false  # diagnostic: also log the cosine / relative error against exact Eq. 7
dmc:                          # DeepMind Control (gac.algos.gac.GAC): Algorithm 3, needs score=learned
  _target_: gac.algos.gac.GAC
  demonstrations: ???         # the Workspace passes the loaded demos=<file> (num_demos=<k>)
  sac:                        # the shared SAC learner (conf/algo/base/sac_learner.yaml), bar GAC's own:
    init_temperature: 0.01    # the authors': the sigmoid reward's spread is small (gac_presets/ set it too)
    actor_update_every_steps: 1  # SAC actor step per env step under GAC (the authors'); 4 keeps g_L accurate (docs/imitation.md)
  score: ${score}             # the score group (ScoreLearner sizes, lrs, alpha_g, indicators; DMC: score=learned_${rl})
  reward_hidden_dim: 64       # r_theta: [x, a] -> 64 -> 1 with a sigmoid output (the authors')
  reward_hidden_depth: 1
  reward_sigmoid: true
  reward_state_only: false    # false: r_theta(x, a) (the authors') | true: r_theta(x) (a variant: a reward of where the demos go)
  reward_lr: 1.0e-4           # eta_r: Adam on the Eq. 7 direction (gac_presets/: cpu 1e-4, the authors' 1e-5)
  reward_update_every_steps: 20  # N_theta: a reward step every 20 env steps (the authors')
  reward_update_until: null   # freeze r_theta after this env step, or this fraction of num_steps if <= 1 (null: never)
  reward_lr_decay: constant   # constant | linear (to 0 at reward_update_until)
  warmup_updates: 0           # first updates train only g_psi (the authors': 100)
  reward_normalization: none  # none (the authors') | standardize: SAC sees (r - mu) / sigma (EMA batch statistics)
  expert_batch_size: null     # unused by GAC (its demo batches are score.batch_size)
  initial_batch_size: 1024    # learner initial state-actions per reward step (the authors')
  initial_capacity: 1000      # learner episode starts kept
  reward_states: initial      # initial: Eq. 7 at x0 (Algorithm 3) | demonstrations: at demo states (a variant)
  learner_starts: episodes    # episodes: g_L at the learner's x0~ ~ P_0 (Algorithm 3) | demonstrations: at the demos' x0 (a variant)
  reward_optimizer: adam      # adam (the authors') | sgd: theta + eta_r * direction (Algorithm 3's step)
  sac_reset_every_steps: null # null (the paper) | k: SAC restarts every k env steps while the reward learns (a variant)
  past_learner_weight: 0.0    # 0 (the paper) | lambda: Eq. 7 plus lambda/(1-gamma) (E_demos - E_replay)[grad r], negatives from every past learner (a variant)
  reward_gradient_penalty: 0.0  # 0 (the paper) | lambda_gp: minus lambda_gp/(1-gamma) grad of DAC's WGAN-GP at demo-replay interpolates of the reward's logit (a variant)
  sac_reset_clears_replay: false  # false: the replay is kept across restarts | true: emptied, seed steps again (each restart learns from scratch)
