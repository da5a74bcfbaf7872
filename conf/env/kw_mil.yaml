# Table 1, theta_mil: high benefit of military enrollment. theta* with the military entry reward
# (nonpec_military.not_any_exp_military, -0.56 thousand) raised by 5 thousand dollars.
defaults:
  - kw
  - _self_

name: kw_mil
horizon: 10               # short life cycle (ages 16-25) so the seed sweeps fit on 2 CPU cores
init_noise: 2.0           # estimators start at theta* + 2 * scale * N(0, 1) (seeded per run)
theta_edits:
  nonpec_military.not_any_exp_military: 5.0
