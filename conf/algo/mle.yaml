# Exact maximum likelihood (nested fixed point with the exact score gradient): Table 1's oracle.
name: mle
kw:                       # Keane-Wolpin (gac.algos.kw.estimators.mle_objective)
  _target_: gac.algos.kw.build.mle   # the estimator's builder (gac/algos/kw/build.py)
  form: occupancy         # occupancy (one forward pass of a signed measure; default, faster) | q_gradient (exact Bellman scores)
  std_errors: true        # BHHH and sandwich standard errors in theta.json (Hessian by 2 x 63 gradient passes)
  lr: 0.05                # Adam step size (only with optimizer: adam)
  optimizer: lbfgs        # lbfgs (num_steps = iterations) | adam
  l2: 0.0
tabular:                  # tabular MDPs: gradient ascent on the sampled demonstrations' likelihood
  form: likelihood        # the exact gradient of the (discounted) log-likelihood (gac.tabular.irl)
  lr: 0.1
  optimizer: adam
  l2: 0.0
  discounted: true        # the paper's discounted objective; false: the plain likelihood of the
                          # decisions (the econometric MLE; then BHHH standard errors apply too)
  std_errors: true        # sandwich (and, for the plain likelihood, BHHH) standard errors in theta.json
