# Learned Q-gradients by score-learning (Algorithm 2, gac.score): g_psi regressed by Eq. 4
# against a softly mixed target, optionally the score network s_omega by Eq. 5.
# Read by gac.score.ScoreLearner(obs_dim, action_dim, dim_theta, discount, **these fields).
# Types and ranges: gac.settings.schema.ScoreSchema.
name: learned
preset: null              # the generic values; on DMC the env picks learned_cpu / learned_paper (preset: cpu | paper)
hidden_dim: 1024          # width of g_psi and s_omega (the paper's 1024 x 2 MLPs)
hidden_depth: 2           # hidden layers of g_psi and s_omega
lr_q_gradient: 3.0e-4     # eta_psi, Adam step size of g_psi (Eq. 4)
lr_score: 3.0e-4          # eta_omega, Adam step size of s_omega (Eq. 5)
alpha_g: 0.005            # target Q-gradient mixing rate: bar psi <- (1 - alpha_g) bar psi + alpha_g psi
target_update_every: 1    # ... applied every this many Eq. 4 steps
num_q_updates: 1          # N_psi, Eq. 4 steps per score-learning iteration
q_update_every_steps: 1   # GAC on DMC: those N_psi steps only every k-th env step (k > 1: an approximation,
                          # g lags the moving target k x longer, for 1/k of the Eq. 4 cost; tracking
                          # error on the tabular ground truth: docs/score.md)
batch_size: 256           # transitions per Eq. 4 / Eq. 5 step
use_score_net: false      # GAC needs only g_psi; true also trains s_omega (Eq. 5, for Eq. 9)
num_indicators: 0         # > 0: one g_psi with a learner/expert indicator input (2 for GAC)
precision: float32        # float32 | bfloat16 | auto: g_psi's (and s_omega's) matmuls in bf16 under autocast,
                          # float32 weights and outputs; GAC's dim-theta output layer several x cheaper
                          # on AVX512-BF16 CPUs and GPUs, many x dearer on AVX2-only CPUs
                          # (bench/results/algos.md); auto: bf16 only where it measures faster here
reward_grad: auto         # per-sample grad_theta r: auto (closed form when possible) | func | closed_form
# gamma of Eq. 4, inherited from the environment (tabular/KW `gamma`, else the RL preset's `discount`)
discount: ${oc.select:env.gamma,${oc.select:rl.discount,0.99}}
guard:                    # the Q-gradient guard (GAC on DMC, gac.score.guard.QGradientGuard)
  factor: 20.0            # skip a reward step when g's Eq. 4 loss or target norm since the last one
                          # exceeds this x its running median (null: watch and log only)
  patience: 250           # skipped reward steps in a row (x N_theta env steps) that end the run as diverged
  window: 2000            # accepted Eq. 4 steps the running medians are taken over
  min_history: 500        # Eq. 4 steps before the guard judges
