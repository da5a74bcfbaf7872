# Gradient Actor-Critic (Algorithm 3): MaxEnt IRL along the Q-gradient difference of Theorem 2.
# Each environment family reads its own section; `score=` picks exact or learned Q-gradients.
name: gac
tabular:                  # gridworld and other tabular MDPs (gac.tabular.irl)
  lr: 0.1                 # step size of gradient ascent on the discounted log-likelihood
  optimizer: adam         # adam | sgd
  l2: 0.0                 # optional ridge penalty on theta
