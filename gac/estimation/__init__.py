"""Pieces shared by the tabular and Keane-Wolpin estimators: NumPy gradient ascent and stepwise
scipy optimizers (optim), standard errors of M-estimators (inference)."""
