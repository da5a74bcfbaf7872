# @package _global_
# Table 1 at T = 10 (ages 16-25; docs/kw.md "Measured results"): kw_edu and kw_mil, 100
# demonstrations, the exact estimators at their own defaults (gac with score=exact by Adam, gcl by
# Adam, mle by L-BFGS, msm by least squares), 200 steps, three seeds:
#   gac-train -m experiment=table1_t10 hydra.sweep.dir=outputs/table1_t10
#   gac-report outputs/table1_t10 out=docs/results/table1_t10.md
# The second T = 10 table, with the ridge prior toward the start (1 / (init_noise^2 * num_demos)):
#   gac-train -m experiment=table1_t10 protocol.name=table1_t10_l2 protocol.l2=0.0025 \
#     hydra.sweep.dir=outputs/table1_t10_l2
protocol:
  name: table1_t10
  horizon: 10
  l2: 0.0                 # the no-prior table (docs/results/table1_t10.json)
algo:
  kw:
    l2: ${protocol.l2}
env:
  horizon: ${protocol.horizon}
num_steps: 200
hydra:
  sweeper:
    params:
      env: kw_edu,kw_mil
      algo: gac,mle,gcl,msm
      seed: 0,1,2
