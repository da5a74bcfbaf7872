# @package _global_
# Table 1 at the full life cycle (T = 50, ages 16-65, 59.3M states): kw_edu and kw_mil, the exact
# estimators (gac with score=exact by the occupancy route, mle, gcl, msm) over three seeds:
#   gac-train -m experiment=table1_full hydra.sweep.dir=outputs/table1_full
# GAC with learned Q-gradients (a separate sweep: the score group differs), at T = 30, by Adam:
#   gac-train -m experiment=table1_full algo=gac score=learned_kw protocol.horizons.gac=30 \
#     protocol.optimizers.gac=adam hydra.sweep.dir=outputs/table1_full/learned
# GCL's importance weights against the horizon (train/effective_sample_size), T = 10 and 30:
#   gac-train -m experiment=table1_full algo=gcl protocol.horizons.gcl=10,30 \
#     hydra.sweep.dir=outputs/table1_full/gcl_horizons
#   gac-report outputs/table1_full       # a cell per (algo, horizon) where an env has several,
#                                        # and GCL's effective sample size per cell (diagnostics)
# One exact gradient at T = 50 costs ~10 CPU s here (bench/results/kw.md; 6 GB for the cached
# designs and the policy), ~25 s wall beside a second job, and an L-BFGS iteration 1-2 of them:
# 200 iterations took ~1 h 45 min (seed 0). So exact GAC (the paper's row) and GCL (cheap: a solve
# per 10 steps, ~9 min a run) run at T = 50, the oracle MLE at T = 30 (~7x fewer states; 200
# L-BFGS iterations took 8 min) and MSM at T = 20: its 2000 criterion evaluations (each a solve and
# the exact moments) took 2.9 s each at T = 30 beside a second job (seed 0: 27 steps of 10 in
# 12 min, ~1 h 36 min a run, 10 h for its six), ~6x fewer states at T = 20. That keeps three
# seeds of all of them near 8 hours of the machine with two jobs at a time.
protocol:
  name: table1_full
  horizon: 50               # any algorithm without an entry below
  horizons:                 # per algorithm (the horizon is stated per cell by gac-report)
    gac: 50
    mle: 30
    gcl: 50
    msm: 20
  optimizers:               # per algorithm (algo.kw.optimizer): the exact likelihood methods by
    gac: lbfgs              # L-BFGS, since at T = 50 Adam's 200 steps at lr 0.1 stop far from the
    mle: lbfgs              # optimum (exact GAC, seed 0: log-likelihood per agent -23.1 against
    gcl: adam               # -9.06 at the truth, still rising; docs/results/runs/table1_full_adam/);
    msm: least_squares      # GCL's gradient is stochastic, so Adam; MSM fits its moments by
                            # least squares (Powell's 2000 evaluations at T = 20, seed 0, ended at
                            # 3x / 6x the truth's criterion, reward MSE 34x / 3x the start's)
algo:
  kw:
    optimizer: ${oc.select:protocol.optimizers.${algo.name},adam}
    l2: 0.0025              # a ridge prior toward theta_init matching the start's noise,
                            # 1 / (init_noise^2 * num_demos) = 1 / (2^2 * 100), as in Table 1's
                            # second T = 10 table: without it 100 life cycles do not pin 63
                            # parameters down and the exact estimators' reward MSE grows as they
                            # converge (exact GAC, L-BFGS, seed 0, kw_edu: 9.3 at step 70, 106
                            # at step 200; docs/results/runs/table1_full_noprior/)
    std_errors: false       # at T = 50 they cost ~35 min a run (126 gradient passes), and with
                            # the prior above they are not computed (they would be those of the
                            # unpenalised objective); for a run with l2=0, `gac-evaluate
                            # run=<dir> std_errors=true` adds them afterwards (mle, exact gac)
env:
  horizon: ${oc.select:protocol.horizons.${algo.name},${protocol.horizon}}
hydra:
  sweeper:
    params:
      env: kw_edu,kw_mil
      algo: gac,mle,gcl,msm
      seed: 0,1,2
