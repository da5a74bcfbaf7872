"""Keane-Wolpin flow rewards r_theta(s, a) and their exact Jacobian d r / d theta.

Work (white collar, blue collar, military): r = wage + c_a . z_a(s) with wage = exp(x_a(s) . beta_a)
/ 1000 (thousands of dollars); school and home: r = c_a . z_a(s). The reward is nonlinear in theta
through the wage, so d r / d theta = wage * x_a for log-wage coefficients and z_a for the others
(the reward gradient Theorem 1 needs). Covariates are functions of (core state, period, type).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gac.envs.kw.params import ACTIONS, NUM_ACTIONS, OCCUPATIONS, SCHOOL, KWParams
from gac.envs.kw.states import E_BC, E_MIL, E_WC, LAG, SCHOOLING

_OCC_COLUMN = {"white_collar": E_WC, "blue_collar": E_BC, "military": E_MIL}


def covariate(name: str, states: np.ndarray, period: int, type_id: int) -> np.ndarray:
    """Covariate `name` (as in the parameter tables) for core states (S, 5) -> (S,) float64."""
    school = states[:, SCHOOLING]
    lag = states[:, LAG]
    n = len(states)
    flags = {
        "constant": np.ones(n),
        "period": np.full(n, float(period)),
        "is_minor": np.full(n, float(period < 2)),
        "is_young_adult": np.full(n, float(2 <= period <= 4)),
        "is_adult": np.full(n, float(period >= 5)),
        "exp_school": school,
        "hs_graduate": school >= 12,
        "co_graduate": school >= 16,
        "common_hs_graduate": school >= 12,
        "common_co_graduate": school >= 16,
        "returns_to_high_school": (lag != SCHOOL) & (school < 12),
        "returns_to_college": (lag != SCHOOL) & (school >= 12),
        "military_dropout": states[:, E_MIL] == 1,
    }
    if name in flags:
        return np.asarray(flags[name], dtype=float)
    if name.startswith("type_"):
        return np.full(n, float(type_id == int(name.removeprefix("type_"))))
    for occ, col in _OCC_COLUMN.items():
        e = states[:, col].astype(float)
        a = ACTIONS.index(occ)
        derived = {
            f"exp_{occ}": e,
            f"exp_{occ}_square": e**2 / 100.0,
            f"any_exp_{occ}": e > 0,
            f"not_any_exp_{occ}": e == 0,
            f"work_{occ}_lagged": lag == a,
            f"not_exp_{occ}_lagged": (e > 0) & (lag != a),
        }
        if name in derived:
            return np.asarray(derived[name], dtype=float)
    raise ValueError(f"unknown Keane-Wolpin covariate {name!r}")


class Design(NamedTuple):
    """Covariates of one period and type: wage_x[a] (S, n_wage_a) (None for school/home),
    nonpec_z[a] (S, n_nonpec_a); columns follow KWReward.wage_idx[a] / nonpec_idx[a]."""

    wage_x: tuple[np.ndarray | None, ...]
    nonpec_z: tuple[np.ndarray, ...]


class KWReward:
    """The KW97-extended reward as a function of theta (63,), evaluated per (period, type)."""

    def __init__(self, params: KWParams) -> None:
        self.num_params = len(params.theta)
        self.wage_idx: list[np.ndarray | None] = []
        self.wage_cov: list[tuple[str, ...]] = []
        self.nonpec_idx: list[np.ndarray] = []
        self.nonpec_cov: list[tuple[str, ...]] = []
        for a, name in enumerate(ACTIONS):
            wage = params.terms.get(f"wage_{name}", ())
            nonpec = params.terms[f"nonpec_{name}"]
            has_wage = a in OCCUPATIONS
            self.wage_idx.append(np.array([i for i, _ in wage]) if has_wage else None)
            self.wage_cov.append(tuple(c for _, c in wage) if has_wage else ())
            self.nonpec_idx.append(np.array([i for i, _ in nonpec], dtype=int))
            self.nonpec_cov.append(tuple(c for _, c in nonpec))

    def design(self, states: np.ndarray, period: int, type_id: int, dtype=np.float64) -> Design:
        """Covariate matrices of core states (S, 5) at `period` for latent type `type_id`."""
        cache: dict[str, np.ndarray] = {}

        def cols(names: tuple[str, ...]) -> np.ndarray:
            for c in names:
                if c not in cache:
                    cache[c] = covariate(c, states, period, type_id)
            return np.stack([cache[c] for c in names], axis=1).astype(dtype, copy=False)

        wage_x = tuple(
            cols(self.wage_cov[a]) if self.wage_idx[a] is not None else None
            for a in range(NUM_ACTIONS)
        )
        nonpec_z = tuple(cols(self.nonpec_cov[a]) for a in range(NUM_ACTIONS))
        return Design(wage_x, nonpec_z)

    def wages(self, theta: np.ndarray, design: Design) -> list[np.ndarray | None]:
        """wage[a] = exp(x_a . beta_a) / 1000, (S,) per work action (None for school/home)."""
        out: list[np.ndarray | None] = []
        for a in range(NUM_ACTIONS):
            x = design.wage_x[a]
            if x is None:
                out.append(None)
            else:
                beta = theta[self.wage_idx[a]].astype(x.dtype)
                out.append(np.exp(x @ beta - np.log(1000.0)).astype(x.dtype, copy=False))
        return out

    def values(
        self, theta: np.ndarray, design: Design, wages: list[np.ndarray | None] | None = None
    ) -> np.ndarray:
        """r_theta(s, a), (S, A) in thousands of dollars."""
        wages = self.wages(theta, design) if wages is None else wages
        z0 = design.nonpec_z[0]
        r = np.empty((len(z0), NUM_ACTIONS), dtype=z0.dtype)
        for a in range(NUM_ACTIONS):
            r[:, a] = design.nonpec_z[a] @ theta[self.nonpec_idx[a]].astype(z0.dtype)
            if wages[a] is not None:
                r[:, a] += wages[a]
        return r

    def contract(
        self,
        theta: np.ndarray,
        design: Design,
        weights: np.ndarray,
        wages: list[np.ndarray | None] | None = None,
    ) -> np.ndarray:
        """sum_a weights[s, a] * d r(s, a) / d theta, (S, d): e.g. E_{a ~ pi}[grad r] (Eq. 4)."""
        wages = self.wages(theta, design) if wages is None else wages
        out = np.zeros((len(weights), self.num_params), dtype=design.nonpec_z[0].dtype)
        for a in range(NUM_ACTIONS):
            w = weights[:, a : a + 1]
            out[:, self.nonpec_idx[a]] += w * design.nonpec_z[a]
            if wages[a] is not None:
                out[:, self.wage_idx[a]] += (w * wages[a][:, None]) * design.wage_x[a]
        return out

    def jacobian(self, theta: np.ndarray, design: Design) -> np.ndarray:
        """d r(s, a) / d theta, (S, A, d) dense (small problems and tests)."""
        eye = np.eye(NUM_ACTIONS)
        n = len(design.nonpec_z[0])
        return np.stack(
            [
                self.contract(theta, design, np.broadcast_to(eye[a], (n, NUM_ACTIONS)))
                for a in range(NUM_ACTIONS)
            ],
            axis=1,
        )

    def directional(self, theta: np.ndarray, design: Design, direction: np.ndarray) -> np.ndarray:
        """(d r(s, a) / d theta) . direction, (S, A): the reward change along `direction`."""
        wages = self.wages(theta, design)
        dtype = design.nonpec_z[0].dtype
        out = np.empty((len(design.nonpec_z[0]), NUM_ACTIONS), dtype=dtype)
        for a in range(NUM_ACTIONS):
            out[:, a] = design.nonpec_z[a] @ direction[self.nonpec_idx[a]].astype(dtype)
            if wages[a] is not None:
                out[:, a] += wages[a] * (
                    design.wage_x[a] @ direction[self.wage_idx[a]].astype(dtype)
                )
        return out


def state_features(states: np.ndarray, period: int, type_id: int) -> np.ndarray:
    """The paper's 25-dimensional state vector, (S, 25) float32: period; experience in wc, bc, mil,
    school; lagged choice one-hot (5); type one-hot (4); exp^2/100 (3); hs/co graduate (2);
    any experience (3); is_minor, is_young_adult; military_dropout."""
    n = len(states)
    e = states[:, :3].astype(np.float32)
    school = states[:, SCHOOLING].astype(np.float32)
    lag = np.eye(NUM_ACTIONS, dtype=np.float32)[states[:, LAG]]
    typ = np.zeros((n, 4), dtype=np.float32)
    typ[:, type_id] = 1.0
    cols = [
        np.full((n, 1), period, np.float32),
        e,
        school[:, None],
        lag,
        typ,
        e**2 / 100.0,
        (school >= 12)[:, None],
        (school >= 16)[:, None],
        (e > 0),
        np.full((n, 1), period < 2, np.float32),
        np.full((n, 1), 2 <= period <= 4, np.float32),
        (states[:, E_MIL] == 1)[:, None],
    ]
    return np.concatenate([np.asarray(c, dtype=np.float32) for c in cols], axis=1)
