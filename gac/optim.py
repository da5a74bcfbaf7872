"""One NumPy Adam for gradient *ascent*, shared by the tabular and the Keane-Wolpin loops
(`gac.tabular.irl.Adam`, `gac.algos.kw.estimators.adam_update`)."""

from __future__ import annotations

import numpy as np


def adam_ascent_step(
    x: np.ndarray,
    grad: np.ndarray,
    m: np.ndarray,
    v: np.ndarray,
    step: int,
    lr: float,
    beta1: float = 0.9,
    beta2: float = 0.999,
    eps: float = 1e-8,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """One Adam step *up* `grad` from `x` with moments (m, v) after `step` steps; returns the
    new (x, m, v, step)."""
    step += 1
    m = beta1 * m + (1 - beta1) * grad
    v = beta2 * v + (1 - beta2) * grad**2
    m_hat = m / (1 - beta1**step)
    v_hat = v / (1 - beta2**step)
    return x + lr * m_hat / (np.sqrt(v_hat) + eps), m, v, step
