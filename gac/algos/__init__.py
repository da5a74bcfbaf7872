"""One algorithm per file; `gac.algos.sac` is the RL learner the others reuse."""
