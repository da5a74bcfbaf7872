# gac-train: one entry point for every environment family and algorithm.
#   gac-train env=<name> algo=<name> score=<exact|learned> [seed=..] [num_steps=..]
# Types and ranges of the keys below and of rl, score, env and algo.dmc: gac/settings/schema.py.
defaults:
  - score: exact          # how Q-gradients are obtained: exact (tabular) | learned (score-learning);
                          # DMC env configs override it to learned (before env, so they can)
  - env: gridworld        # environment (and its family's Workspace)
  - algo: gac             # IRL / imitation / RL algorithm
  - rl: cpu               # SAC preset for DMC families: cpu | paper
  - logger: jsonl         # jsonl (plain files only) | wandb (also wandb, offline by default)
  - _self_
  - experiment: none      # a protocol, e.g. experiment=smoke shrinks every budget (after _self_: it wins; none: no protocol)

seed: 0                   # seeds Python, NumPy and torch once; same seed, same metrics
num_steps: ${env.num_steps}   # the run's budget: env steps (RL) or optimisation steps (tabular IRL)
device: cpu               # torch device for learned components
num_threads: 1            # torch and BLAS threads per job (gac.run.threads): small networks run fastest on one
                          # (torch's default count ran gac-transfer 15x slower); raise it for big
                          # ones; null: torch's default (a parallel launcher's share of the cores)
progress: auto            # tqdm progress bar: auto (on a terminal, off in a log file) | true | false
demos: null               # imitation on DMC: path of a demonstrations file (gac-demos writes one)
num_demos: null           # ... and how many of its episodes to use (null: all)
demo_selection: first     # ... which: first (the file's first k, every seed alike) | random (k drawn by the seed, the authors')

hydra:
  run:    # <time>_<6 random hex>: runs started in the same second never share a directory
    dir: outputs/${env.name}/${algo.name}/${now:%Y-%m-%d_%H-%M-%S}_${run_id:}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d_%H-%M-%S}_${run_id:}
    subdir: ${env.name}__${algo.name}__seed${seed}__${hydra.job.num}
  output_subdir: null   # gac.commands.cli writes .hydra/ itself, after checking the run directory
  callbacks:            # a sweep whose jobs ran in other processes still reports its failures
    failed_jobs:
      _target_: gac.commands.cli.FailedJobsCallback
  help:                 # `gac-train --help`: the usage and the groups (Hydra's default prints the whole config)
    app_name: gac-train
    template: |-
      gac-train: train one run (or a sweep) for any environment family and algorithm.

      Usage: gac-train [group=option ...] [key=value ...]
             gac-train -m seed=0,1,2 env=walker_walk algo=gac     (a sweep; gac-report <sweep dir>)

      == Groups (group=option) ==
      $APP_CONFIG_GROUPS

      The composed config: gac-train [overrides] --cfg job. Keys and run files: docs/runs.md;
      the README's first commands; Hydra's own flags: gac-train --hydra-help.
  job_logging:          # Hydra's default, less the INFO lines dm_control's imports print
    loggers:
      absl: {level: WARNING}
      OpenGL: {level: WARNING}
  job:
    chdir: false
