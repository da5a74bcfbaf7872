"""Reward estimators on Keane-Wolpin (Table 1): exact GAC and MLE, GCL, learned GAC, MSM.

`estimators` (the shared gradient-ascent loop and the exact objectives), `learned` (GAC with
Q-gradients learned by Eq. 4), `msm` (the simulated-moments baseline). The model itself lives
in `gac.envs.kw`; the KW Workspace builds an estimator from the algo config's `kw._target_`.
"""
