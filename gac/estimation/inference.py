"""Standard errors of an M-estimator from per-unit scores and the Hessian of its objective.

Shared by the tabular (`gac.tabular.inference`) and Keane-Wolpin (`gac.envs.kw.inference`)
estimators. With S the (N, p) matrix of per-unit (trajectory, agent) scores and H the Hessian of
the total objective at theta-hat:
- BHHH (outer product of the scores): Cov = (S^T S)^{-1}, valid when the objective is a
  log-likelihood (the information equality);
- sandwich: Cov = H^{-1} (S^T S) H^{-1}, valid for any M-estimator (a discounted likelihood,
  moment matching) and robust to misspecification.
Parameters with scale 0 are frozen (known constants, e.g. a normalisation): excluded from the
inversions, NaN standard errors. Inversions run in scaled units u = theta / scale, so parameters
of very different sizes do not make them ill-conditioned.
"""

from __future__ import annotations

import numpy as np

Z_95 = 1.959963984540054  # two-sided 95% normal quantile: intervals theta-hat +- Z_95 se


def free_parameters(scale: np.ndarray) -> np.ndarray:
    """Indices of the parameters with a positive scale; ValueError if there are none."""
    free = np.flatnonzero(np.asarray(scale) > 0)
    if free.size == 0:
        raise ValueError("no free parameters (every scale is 0)")
    return free


def _embed(cov_free: np.ndarray, free: np.ndarray, d: int) -> np.ndarray:
    out = np.full((d, d), np.nan)
    out[np.ix_(free, free)] = cov_free
    return out


def _inverse(matrix: np.ndarray, what: str, rcond: float | None = None) -> np.ndarray:
    """The inverse of a symmetric matrix; ValueError if it is singular, or (with `rcond`) if its
    smallest eigenvalue magnitude is below `rcond` times its largest (a direction the data do not
    pin down, blurred to a tiny nonzero value by finite differences)."""
    singular = False
    if rcond is not None:
        magnitudes = np.abs(np.linalg.eigvalsh(0.5 * (matrix + matrix.T)))
        singular = not magnitudes.max() > 0 or magnitudes.min() <= rcond * magnitudes.max()
    if not singular:
        try:
            return np.linalg.inv(matrix)
        except np.linalg.LinAlgError:
            pass
    raise ValueError(
        f"the {what} is singular over the {len(matrix)} free parameters: some are not "
        "identified from these demonstrations (e.g. an MLE at infinity, or a constant reward "
        "shift); freeze them (scale 0)"
    )


def covariances(
    scores: np.ndarray, hessian: np.ndarray, scale: np.ndarray, rcond: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(BHHH, sandwich) covariance matrices in model units, (d, d), NaN for frozen parameters;
    scores (N, d) per unit, hessian (d, d) of the total objective; inverted in scaled units
    (`rcond`: also refuse nearly singular matrices, see `_inverse`)."""
    free = free_parameters(scale)
    s = np.asarray(scale, dtype=np.float64)[free]
    s_u = scores[:, free] * s  # scores w.r.t. u
    opg_u = s_u.T @ s_u
    h_u = hessian[np.ix_(free, free)] * np.outer(s, s)
    bhhh_u = _inverse(opg_u, "outer product of the scores", rcond)
    h_inv = _inverse(h_u, "Hessian", rcond)
    sandwich_u = h_inv @ opg_u @ h_inv
    to_theta = np.outer(s, s)
    d = scores.shape[1]
    return _embed(bhhh_u * to_theta, free, d), _embed(sandwich_u * to_theta, free, d)


def contrast_std_error(cov: np.ndarray, c: np.ndarray) -> float:
    """Standard error of c . theta-hat, sqrt(c^T Cov c). NaN rows of `cov` (frozen parameters) are
    known constants with no variance; NaN if every parameter the contrast uses is frozen."""
    cov, c = np.asarray(cov, dtype=np.float64), np.asarray(c, dtype=np.float64)
    used = np.flatnonzero(c)
    used = used[~np.isnan(np.diag(cov)[used])]
    if used.size == 0:
        return float("nan")
    block = cov[np.ix_(used, used)]
    return float(np.sqrt(c[used] @ block @ c[used]))


def central_difference_jacobian(
    gradient, theta: np.ndarray, scale: np.ndarray, step: float = 1e-3
) -> np.ndarray:
    """The Jacobian of `gradient(theta) -> (d,)` (the Hessian of the objective it is the gradient
    of), (d, d) in model units: central differences with step `step` in scaled units (theta_j +-
    step * scale_j), symmetrised; rows and columns of frozen parameters (scale 0) are NaN; two
    gradient calls per free parameter."""
    theta = np.asarray(theta, dtype=np.float64)
    scale = np.asarray(scale, dtype=np.float64)
    free = free_parameters(scale)
    h_u = np.empty((free.size, free.size))
    for col, j in enumerate(free):
        e = np.zeros_like(theta)
        e[j] = step * scale[j]
        up, down = gradient(theta + e)[free], gradient(theta - e)[free]
        h_u[:, col] = (up - down) * scale[free] / (2.0 * step)  # d g_u / d u_j
    h_u = 0.5 * (h_u + h_u.T)
    out = np.full((len(theta), len(theta)), np.nan)
    out[np.ix_(free, free)] = h_u / np.outer(scale[free], scale[free])
    return out
