# Method of Simulated Moments, the econometric baseline (gac.algos.kw.msm): exact expected moments,
# diagonal inverse-bootstrap-variance weights, derivative-free optimizer.
name: msm
kw:
  _target_: gac.algos.kw.build.msm   # the estimator's builder (gac/algos/kw/build.py)
  optimizer: powell       # powell | nelder-mead
  evals_per_step: 10      # criterion evaluations = num_steps * evals_per_step
  age_bands: [3, 6]       # period cut points of the lag->choice transition moments
  num_boot: 200           # bootstrap resamples of the demonstrations for the weights
  var_floor: 1.0e-4       # floor on the bootstrap variances
  bound: 50.0             # Powell box |u| <= bound in scale units (5 thousand $, 0.5 log-wage)
  l2: 0.0                 # ridge on u, as num_demos * l2 * |u|^2 (the likelihood methods' prior)
