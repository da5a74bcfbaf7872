"""Standard errors of the exact Keane-Wolpin MLE and of exact GAC from the Bellman scores.

The Bellman score s_k(s, a) = d log pi_k(a|s) / d theta is the per-choice score of the (plain,
undiscounted) log-likelihood, so agent i's score is s_i = sum_k s_k(s_ik, a_ik) (one backward pass
with Q-gradients at the demonstrated state-actions). At the MLE theta-hat:
- BHHH (outer product of the scores): Cov = (S^T S)^{-1}, S the (N, p) matrix of the s_i;
- sandwich: Cov = H^{-1} (S^T S) H^{-1}, H the Hessian of the total log-likelihood, by central
  differences of its analytic gradient (the occupancy route, `gac.envs.kw.occupancy`) over the
  free coordinates in scaled units u = theta / scale (the covariance algebra: `gac.estimation.inference`).
Exact GAC (`discounted=True`) maximises the discounted log-likelihood sum_k delta^k log pi_k, an
M-estimator but not a likelihood: its per-agent scores are sum_k delta^k s_k(s_ik, a_ik), H is the
Hessian of the total discounted log-likelihood, and only the sandwich applies (no BHHH).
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
from gac.envs.kw.paths import PathRewards, discount_weights
from gac.envs.kw.simulate import Demos
from gac.envs.kw.solve import KWModel, backward_pass
from gac.estimation.inference import central_difference_jacobian, contrast_std_error, covariances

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


def score_contributions(
    model: KWModel, theta: np.ndarray, demos: Demos, discounted: bool = False
) -> np.ndarray:
    """Per-agent scores s_i = sum_k w_k d log pi_k(a_ik | s_ik) / d theta, (N, d), w_k = 1 (or
    delta^k with `discounted`): the Bellman scores (1 / sigma) (G_k(s, a) - Gbar_k(s)) at the
    demonstrated state-actions, weighted and summed over periods."""
    res = backward_pass(model, theta, keep_policy=False, gradient=True, query=demos.query())
    n, t = demos.state.shape
    per_choice = (res.query_g - res.query_gbar) / model.sigma  # (N * T, d), agent-major
    w = discount_weights(t, model.delta) if discounted else np.ones(t)
    return np.einsum("ntd,t->nd", per_choice.reshape(n, t, model.num_params), w)


def total_log_likelihood_gradient(
    model: KWModel,
    theta: np.ndarray,
    demos: Demos,
    paths: PathRewards | None = None,
    discounted: bool = False,
) -> np.ndarray:
    """Gradient of sum_i sum_k w_k log pi_k(a_ik | s_ik) (w_k = 1, or delta^k with
    `discounted`) by the occupancy route, (d,)."""
    paths = PathRewards(model, demos) if paths is None else paths
    sol = backward_pass(model, theta, policy_as="probability", keep_wages=True)
    grad = log_likelihood_gradient(
        model, theta, sol.policy, demos, paths, discounted, log=False, overwrite=True,
        wages=sol.wages,
    )  # fmt: skip
    return demos.num_agents * grad


def log_likelihood_hessian(
    model: KWModel,
    theta: np.ndarray,
    demos: Demos,
    scale: np.ndarray | None = None,
    step: float = 1e-3,
    discounted: bool = False,
) -> np.ndarray:
    """Hessian of the total (or, with `discounted`, the total discounted) log-likelihood in
    model units, (d, d): central differences of the analytic gradient with step `step` in scaled
    units (theta_j +- step * scale_j), symmetrised; rows and columns of frozen parameters (scale
    0) are NaN; 2 gradients per free parameter."""
    scale = parameter_scale(model.params.names) if scale is None else np.asarray(scale, float)
    paths = PathRewards(model, demos)
    return central_difference_jacobian(
        lambda t: total_log_likelihood_gradient(model, t, demos, paths, discounted),
        theta,
        scale,
        step,
    )


def contrast_vector(names: tuple[str, ...], weights: Mapping[str, float]) -> np.ndarray:
    """c (d,) with c[param_index(name)] = weight for each "category.name" in `weights`."""
    c = np.zeros(len(names))
    for key, w in weights.items():
        c[param_index(names, key)] += float(w)
    return c


def std_errors(
    model: KWModel,
    theta: np.ndarray,
    demos: Demos,
    hessian: np.ndarray | None = None,
    scale: np.ndarray | None = None,
    contrasts: Mapping[str, Mapping[str, float]] = CONTRASTS,
    step: float = 1e-3,
    discounted: bool = False,
) -> dict:
    """Standard errors of the MLE `theta` (model units) from `demos`, or with `discounted` of
    exact GAC's estimate (the discounted log-likelihood's maximiser: sandwich only).

    hessian: (d, d) Hessian of the total (discounted) log-likelihood in model units (default:
    central differences, `log_likelihood_hessian`). scale: per-parameter scale, 0 freezes a parameter
    (default: all 63 free). Returns a JSON-ready dict: `names`, `free` (bool per parameter),
    `std_err_bhhh` and `std_err_sandwich` (per parameter, NaN for frozen ones), `cov_bhhh` and
    `cov_sandwich` (nested lists), `num_agents`, and `contrasts`: per name its `weights`,
    `value` (c . theta) and `std_err_bhhh` / `std_err_sandwich`. With `discounted` the BHHH
    entries are None and `std_err_bhhh_note` says why.
    """
    theta = np.asarray(theta, dtype=np.float64)
    names = model.params.names
    scale = parameter_scale(names) if scale is None else np.asarray(scale, dtype=np.float64)
    if hessian is None:
        hessian = log_likelihood_hessian(model, theta, demos, scale, step, discounted)
    scores = score_contributions(model, theta, demos, discounted)
    cov_b, cov_s = covariances(scores, hessian, scale)
    plain = not discounted  # BHHH rests on the information equality of a likelihood
    out_contrasts = {}
    for name, weights in contrasts.items():
        c = contrast_vector(names, weights)
        out_contrasts[name] = {
            "weights": dict(weights),
            "value": float(c @ theta),
            "std_err_bhhh": contrast_std_error(cov_b, c) if plain else None,
            "std_err_sandwich": contrast_std_error(cov_s, c),
        }
    out = {
        "names": list(names),
        "free": (scale > 0).tolist(),
        "std_err_bhhh": np.sqrt(np.diag(cov_b)).tolist() if plain else None,
        "std_err_sandwich": np.sqrt(np.diag(cov_s)).tolist(),
        "cov_bhhh": cov_b.tolist() if plain else None,
        "cov_sandwich": cov_s.tolist(),
        "num_agents": demos.num_agents,
        "contrasts": out_contrasts,
    }
    if not plain:
        out["std_err_bhhh_note"] = (
            "BHHH needs a likelihood (algo=mle); exact GAC maximises the discounted "
            "log-likelihood, which is not one, so only the sandwich applies"
        )
    return out
