# gac-counterfactual (gac.commands.cli.counterfactual): Figure 1, first-order (Eq. 9)
# prediction of the policy under subsidies vs the exact re-solve.
defaults:
  - env: kw
  - _self_

theta: true                 # true (the env's true theta) | <run dir> with a theta.json estimate
scenarios: [tuition, military]
amounts: [2000, 8000]       # dollars per year (the paper's magnitudes), plotted as in Figure 1
sweep: [250, 500, 1000, 2000, 4000, 8000, 16000]   # sizes for the error-vs-subsidy breakdown
progress: auto              # a tqdm bar of the model solves: auto (on a terminal) | true | false
num_threads: 1              # BLAS (and torch) threads: one per job; more spin against other jobs' cores
env:
  horizon: 30               # ages 16-45 (env.horizon=50 for the full model: about 20 re-solves)

hydra:
  help:
    app_name: gac-counterfactual
    template: |-
      gac-counterfactual: Figure 1, Eq. 9's first-order policy under a subsidy against the re-solve.

      Usage: gac-counterfactual [env=kw|kw_edu|kw_mil] [env.horizon=T] [theta=true|<KW run dir>]
                                [scenarios=[tuition,military]] [amounts=[2000,8000]] [sweep=[...]]

      The composed config: gac-counterfactual [overrides] --cfg job; docs/kw.md.
  run:
    dir: outputs/counterfactual/${env.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
