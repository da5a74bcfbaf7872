# Parallel jobs on this machine (Hydra's joblib launcher; pip install -e '.[cluster]'):
#   gac-train -m hydra/launcher=parallel seed=0,1,2,3 ...
# n_jobs defaults to the core count halved (2-core machine: 2 jobs ... of 1 torch thread each:
# each job runs num_threads=1 torch thread; with num_threads=null gac-train gives each job
# cores // n_jobs threads).
defaults:
  - joblib
n_jobs: ${oc.env:GAC_JOBS,2}
