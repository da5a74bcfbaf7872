# Parallel jobs on this machine (Hydra's joblib launcher; pip install -e '.[cluster]'):
#   gac-train -m hydra/launcher=parallel seed=0,1,2,3 ...
# n_jobs defaults to the core count halved (2-core machine: 2 jobs ... of 1 torch thread each:
# gac-train gives each job cores // n_jobs threads when num_threads is not set).
defaults:
  - joblib
n_jobs: ${oc.env:GAC_JOBS,2}
