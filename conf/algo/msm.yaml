# Method of Simulated Moments, the econometric baseline (gac.algos.kw.msm): exact expected moments,
# diagonal inverse-bootstrap-variance weights, derivative-free optimizers.
name: msm
kw:
  _target_: gac.algos.kw.build.msm   # the estimator's builder (gac/algos/kw/build.py)
  optimizer: least_squares  # least_squares (trust-region least squares on the weighted moment
                          # gaps, forward-difference Jacobian; the default) | powell | nelder-mead
                          # (T = 10, ridge, seed 0: least_squares converges in ~600 evaluations
                          # to reward MSE 0.11 / 1.06 on kw_edu / kw_mil, where Powell's 2000
                          # evaluations end far above the truth's criterion; docs/kw.md)
  evals_per_step: 10      # criterion evaluations = num_steps * evals_per_step
  age_bands: [3, 6]       # period cut points of the lag->choice transition moments
  num_boot: 200           # bootstrap resamples of the demonstrations for the weights
  var_floor: 1.0e-4       # floor on the bootstrap variances
  bound: 50.0             # box |u| <= bound in scale units (5 thousand $, 0.5 log-wage)
  l2: 0.0                 # ridge on u, as num_demos * l2 * |u|^2 (the likelihood methods' prior)
