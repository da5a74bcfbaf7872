# Keane-Wolpin (1997, extended) career decisions as exact MaxEnt DDC (Section 5.1 of the paper).
# 5 actions (white collar, blue collar, military, school, home), 4 latent types, 63 reward params.
name: kw
family: kw
workspace: gac.workspaces.kw.KWWorkspace
num_steps: 200            # estimator budget: gradient steps | L-BFGS iterations | MSM evaluations
table: reestimated        # reestimated (respy's re-estimates, theta*) | published | path to a CSV;
                          # names resolve in $GAC_KW_DIR, else the package's gac/envs/kw/tables/
horizon: 50               # periods T (ages 16..16+T-1); 50 = the full model (59.3M states)
sigma: 2.5                # logit shock scale, thousand dollars (2.5: mean final schooling ~12 y)
exp_caps: null            # null | int | [wc, bc, mil]: occupation experience caps (work
                          # inadmissible at the cap); shrink the state space for tests
theta_edits: {}           # true theta = theta* + these additive edits ("category.name": value,
                          # model units: log-wage coefficients, thousand dollars)
num_demos: 100            # demonstration trajectories simulated from the true theta (seeded)
free: all                 # all (63) | nonpec (26; wage equations held at theta_init)
init_noise: 0.0           # theta_init = theta* + init_noise * scale * N(0, 1) (seeded)
eval_every_steps: 10      # estimator steps between eval metrics and checkpoints (the DMC loop: rl.eval_every_steps)
