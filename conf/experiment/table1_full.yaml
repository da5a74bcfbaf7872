# @package _global_
# Table 1 at the full life cycle (T = 50, ages 16-65, 59.3M states): kw_edu and kw_mil, the exact
# estimators (gac with score=exact by the occupancy route, mle, gcl, msm) over three seeds:
#   gac-train -m experiment=table1_full hydra.sweep.dir=outputs/table1_full
# and GAC with learned Q-gradients (a separate sweep: the score group differs):
#   gac-train -m experiment=table1_full algo=gac score=learned hydra.sweep.dir=outputs/table1_full/learned
#   gac-report outputs/table1_full
# One exact gradient at T = 50 costs about a minute of CPU here (bench/results/kw.md), so the
# whole table is GPU- or cluster-sized (hydra/launcher=slurm); env.horizon=30 gives a cheaper one.
protocol:
  name: table1_full
  horizon: 50
env:
  horizon: ${protocol.horizon}
progress: false
hydra:
  sweeper:
    params:
      env: kw_edu,kw_mil
      algo: gac,mle,gcl,msm
      seed: 0,1,2
