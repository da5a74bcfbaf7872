"""Standard errors of the exact Keane-Wolpin MLE from the Bellman scores.

The Bellman score s_k(s, a) = d log pi_k(a|s) / d theta is the per-choice score of the (plain,
undiscounted) log-likelihood, so agent i's score is s_i = sum_k s_k(s_ik, a_ik) (one backward pass
with Q-gradients at the demonstrated state-actions). At the MLE theta-hat:
- BHHH (outer product of the scores): Cov = (S^T S)^{-1}, S the (N, p) matrix of the s_i;
- sandwich: Cov = H^{-1} (S^T S) H^{-1}, H the Hessian of the total log-likelihood, by central
  differences of its analytic gradient (the occupancy route, `gac.envs.kw.occupancy`) over the
  free coordinates in scaled units u = theta / scale.
Parameters frozen by scale 0 are excluded (NaN standard errors); they count as known constants.
Everything is computed in scaled units (the wage and non-pecuniary coefficients differ by 10x in
size) and reported in model units (log-wage coefficients, thousand dollars).

Reported contrasts (`CONTRASTS`, linear in theta):
- `school_minus_home_at_16`: nonpec_school.constant + nonpec_school.is_minor - nonpec_home.constant,
  the flow reward (thousand $) of a year of school at 16 (period 0) over staying home, for a
  continuing student (lagged choice school, < 12 years) of type 0: the non-pecuniary value of
  staying in school net of the home alternative;
- `wc_minus_bc_return_to_schooling`: wage_white_collar.exp_school - wage_blue_collar.exp_school,
  how much more a year of schooling raises the white-collar log wage than the blue-collar one.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from gac.envs.kw.occupancy import log_likelihood_gradient
from gac.envs.kw.params import param_index, parameter_scale
from gac.envs.kw.paths import PathRewards
from gac.envs.kw.simulate import Demos
from gac.envs.kw.solve import KWModel, backward_pass

CONTRASTS: dict[str, dict[str, float]] = {
    "school_minus_home_at_16": {
        "nonpec_school.constant": 1.0,
        "nonpec_school.is_minor": 1.0,
        "nonpec_home.constant": -1.0,
    },
    "wc_minus_bc_return_to_schooling": {
        "wage_white_collar.exp_school": 1.0,
        "wage_blue_collar.exp_school": -1.0,
    },
}


def score_contributions(model: KWModel, theta: np.ndarray, demos: Demos) -> np.ndarray:
    """Per-agent scores s_i = sum_k d log pi_k(a_ik | s_ik) / d theta, (N, d): the Bellman scores
    (1 / sigma) (G_k(s, a) - Gbar_k(s)) at the demonstrated state-actions, summed over periods."""
    res = backward_pass(model, theta, keep_policy=False, gradient=True, query=demos.query())
    n, t = demos.state.shape
    per_choice = (res.query_g - res.query_gbar) / model.sigma  # (N * T, d), agent-major
    return per_choice.reshape(n, t, model.num_params).sum(axis=1)


def total_log_likelihood_gradient(
    model: KWModel, theta: np.ndarray, demos: Demos, paths: PathRewards | None = None
) -> np.ndarray:
    """Gradient of sum_i sum_k log pi_k(a_ik | s_ik) by the occupancy route, (d,)."""
    paths = PathRewards(model, demos) if paths is None else paths
    sol = backward_pass(model, theta, keep_policy=True)
    grad = log_likelihood_gradient(model, theta, sol.log_policy, demos, paths, discounted=False)
    return demos.num_agents * grad


def _free(scale: np.ndarray) -> np.ndarray:
    free = np.flatnonzero(np.asarray(scale) > 0)
    if free.size == 0:
        raise ValueError("no free parameters (every scale is 0)")
    return free


def log_likelihood_hessian(
    model: KWModel,
    theta: np.ndarray,
    demos: Demos,
    scale: np.ndarray | None = None,
    step: float = 1e-3,
) -> np.ndarray:
    """Hessian of the total log-likelihood in model units, (d, d): central differences of the
    analytic gradient with step `step` in scaled units (theta_j +- step * scale_j), symmetrised;
    rows and columns of frozen parameters (scale 0) are NaN; 2 gradients per free parameter."""
    theta = np.asarray(theta, dtype=np.float64)
    scale = parameter_scale(model.params.names) if scale is None else np.asarray(scale, float)
    free = _free(scale)
    paths = PathRewards(model, demos)
    h_u = np.empty((free.size, free.size))
    for col, j in enumerate(free):
        e = np.zeros_like(theta)
        e[j] = step * scale[j]
        up = total_log_likelihood_gradient(model, theta + e, demos, paths)[free]
        down = total_log_likelihood_gradient(model, theta - e, demos, paths)[free]
        h_u[:, col] = (up - down) * scale[free] / (2.0 * step)  # d g_u / d u_j
    h_u = 0.5 * (h_u + h_u.T)
    out = np.full((len(theta), len(theta)), np.nan)
    out[np.ix_(free, free)] = h_u / np.outer(scale[free], scale[free])
    return out


def contrast_vector(names: tuple[str, ...], weights: Mapping[str, float]) -> np.ndarray:
    """c (d,) with c[param_index(name)] = weight for each "category.name" in `weights`."""
    c = np.zeros(len(names))
    for key, w in weights.items():
        c[param_index(names, key)] += float(w)
    return c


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


def _embed(cov_free: np.ndarray, free: np.ndarray, d: int) -> np.ndarray:
    out = np.full((d, d), np.nan)
    out[np.ix_(free, free)] = cov_free
    return out


def _inverse(matrix: np.ndarray, what: str) -> np.ndarray:
    try:
        return np.linalg.inv(matrix)
    except np.linalg.LinAlgError:
        raise ValueError(
            f"the {what} is singular over the {len(matrix)} free parameters: some are not "
            "identified from these demonstrations (e.g. an MLE at infinity); freeze them (scale 0)"
        ) from None


def covariances(
    scores: np.ndarray, hessian: np.ndarray, scale: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(BHHH, sandwich) covariance matrices in model units, (d, d), NaN for frozen parameters;
    scores (N, d) per agent, hessian (d, d) of the total log-likelihood; inverted in scaled
    units."""
    free = _free(scale)
    s = scale[free]
    s_u = scores[:, free] * s  # scores w.r.t. u
    opg_u = s_u.T @ s_u
    h_u = hessian[np.ix_(free, free)] * np.outer(s, s)
    bhhh_u, h_inv = _inverse(opg_u, "outer product of the scores"), _inverse(h_u, "Hessian")
    sandwich_u = h_inv @ opg_u @ h_inv
    to_theta = np.outer(s, s)
    d = scores.shape[1]
    return _embed(bhhh_u * to_theta, free, d), _embed(sandwich_u * to_theta, free, d)


def std_errors(
    model: KWModel,
    theta: np.ndarray,
    demos: Demos,
    hessian: np.ndarray | None = None,
    scale: np.ndarray | None = None,
    contrasts: Mapping[str, Mapping[str, float]] = CONTRASTS,
    step: float = 1e-3,
) -> dict:
    """Standard errors of the MLE `theta` (model units) from `demos`.

    hessian: (d, d) Hessian of the total log-likelihood in model units (default: central
    differences, `log_likelihood_hessian`). scale: per-parameter scale, 0 freezes a parameter
    (default: all 63 free). Returns a JSON-ready dict: `names`, `free` (bool per parameter),
    `std_err_bhhh` and `std_err_sandwich` (per parameter, NaN for frozen ones), `cov_bhhh` and
    `cov_sandwich` (nested lists), `num_agents`, and `contrasts`: per name its `weights`,
    `value` (c . theta) and `std_err_bhhh` / `std_err_sandwich`.
    """
    theta = np.asarray(theta, dtype=np.float64)
    names = model.params.names
    scale = parameter_scale(names) if scale is None else np.asarray(scale, dtype=np.float64)
    if hessian is None:
        hessian = log_likelihood_hessian(model, theta, demos, scale, step)
    cov_b, cov_s = covariances(score_contributions(model, theta, demos), hessian, scale)
    out_contrasts = {}
    for name, weights in contrasts.items():
        c = contrast_vector(names, weights)
        out_contrasts[name] = {
            "weights": dict(weights),
            "value": float(c @ theta),
            "std_err_bhhh": contrast_std_error(cov_b, c),
            "std_err_sandwich": contrast_std_error(cov_s, c),
        }
    return {
        "names": list(names),
        "free": (scale > 0).tolist(),
        "std_err_bhhh": np.sqrt(np.diag(cov_b)).tolist(),
        "std_err_sandwich": np.sqrt(np.diag(cov_s)).tolist(),
        "cov_bhhh": cov_b.tolist(),
        "cov_sandwich": cov_s.tolist(),
        "num_agents": demos.num_agents,
        "contrasts": out_contrasts,
    }
