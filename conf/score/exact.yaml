# Exact Q-gradients from the known model (tabular environments only): score iteration / linear solve.
name: exact
method: solve           # solve (sparse linear solve) | iteration (Algorithm 1, score iteration)
