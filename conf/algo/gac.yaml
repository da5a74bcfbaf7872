# Gradient Actor-Critic (Algorithm 3): MaxEnt IRL along the Q-gradient difference of Theorem 2.
# Each environment family reads its own section; `score=` picks exact or learned Q-gradients.
name: gac
tabular:                  # gridworld and other tabular MDPs (gac.tabular.irl)
  lr: 0.1                 # step size of gradient ascent on the discounted log-likelihood
  optimizer: adam         # adam | sgd
  l2: 0.0                 # optional ridge penalty on theta
  form: q_gradient        # q_gradient (Eq. 7) | occupancy (Eq. 8): the same gradient, two routes
kw:                       # Keane-Wolpin (gac.algos.kw_estimators): Eq. 7 with exact Q-gradients
  lr: 0.1                 # Adam step size on u = (theta - theta_init) / scale
  optimizer: adam         # adam | lbfgs
  l2: 0.0                 # ridge on u (a prior toward theta_init)
