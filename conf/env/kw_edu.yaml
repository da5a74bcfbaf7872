# Table 1, theta_edu: lower education costs. theta* with tuition (hs_graduate, co_graduate) and
# re-entry costs (returns_to_high_school, returns_to_college) of school halved.
defaults:
  - kw
  - _self_

name: kw_edu
horizon: 10               # short life cycle (ages 16-25) so the seed sweeps fit on 2 CPU cores
init_noise: 2.0           # estimators start at theta* + 2 * scale * N(0, 1) (seeded per run)
theta_edits:
  nonpec_school.hs_graduate: 2.0748
  nonpec_school.co_graduate: 3.5138
  nonpec_school.returns_to_high_school: 11.6298
  nonpec_school.returns_to_college: 5.3460
