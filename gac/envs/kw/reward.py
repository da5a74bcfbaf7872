"""Keane-Wolpin flow rewards r_theta(s, a) and their exact Jacobian d r / d theta.

Work (white collar, blue collar, military): r = wage + c_a . z_a(s) with wage = exp(x_a(s) . beta_a)
/ 1000 (thousands of dollars); school and home: r = c_a . z_a(s). The reward is nonlinear in theta
through the wage, so d r / d theta = wage * x_a for log-wage coefficients and z_a for the others
(the reward gradient Theorem 1 needs). Covariates are functions of (core state, period, type).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gac.envs.kw.params import ACTIONS, NUM_ACTIONS, NUM_TYPES, OCCUPATIONS, SCHOOL, KWParams
from gac.envs.kw.states import E_BC, E_MIL, E_WC, LAG, SCHOOLING

_OCC_COLUMN = {"white_collar": E_WC, "blue_collar": E_BC, "military": E_MIL}


def covariate(name: str, states: np.ndarray, period: int) -> np.ndarray:
    """Covariate `name` (as in the parameter tables) of core states (S, 5) -> (S,) float64.

    Type covariates (`type_k`) are constant within a type and handled by `KWReward` directly.
    """
    school = states[:, SCHOOLING]
    lag = states[:, LAG]
    n = len(states)
    constants = {
        "constant": 1.0,
        "period": float(period),
        "is_minor": float(period < 2),
        "is_young_adult": float(2 <= period <= 4),
        "is_adult": float(period >= 5),
    }
    if name in constants:
        return np.full(n, constants[name])
    if name == "exp_school":
        return school.astype(float)
    if name in ("hs_graduate", "common_hs_graduate"):
        return (school >= 12).astype(float)
    if name in ("co_graduate", "common_co_graduate"):
        return (school >= 16).astype(float)
    if name == "returns_to_high_school":
        return ((lag != SCHOOL) & (school < 12)).astype(float)
    if name == "returns_to_college":
        return ((lag != SCHOOL) & (school >= 12)).astype(float)
    if name == "military_dropout":
        return (states[:, E_MIL] == 1).astype(float)
    for occ, col in _OCC_COLUMN.items():
        if occ not in name:
            continue
        e = states[:, col].astype(float)
        a = ACTIONS.index(occ)
        if name == f"exp_{occ}":
            return e
        if name == f"exp_{occ}_square":
            return e**2 / 100.0
        if name == f"any_exp_{occ}":
            return (e > 0).astype(float)
        if name == f"not_any_exp_{occ}":
            return (e == 0).astype(float)
        if name == f"work_{occ}_lagged":
            return (lag == a).astype(float)
        if name == f"not_exp_{occ}_lagged":
            return ((e > 0) & (lag != a)).astype(float)
    raise ValueError(f"unknown Keane-Wolpin covariate {name!r}")


def _is_type(name: str) -> bool:
    return name.startswith("type_")


class Design(NamedTuple):
    """Type-free covariates of a set of states at one period, stored covariate-major so each
    covariate is a contiguous row: wage_x[a] (n_wage_a, S) (None for school/home), nonpec_z[a]
    (n_nonpec_a, S); rows follow KWReward.wage_idx[a] /
    nonpec_idx[a]. `log_wage0[a]` (S,) = x_a . beta_a - log 1000 is filled by `KWReward.prepare`."""

    wage_x: tuple[np.ndarray | None, ...]
    nonpec_z: tuple[np.ndarray, ...]


class BaseTerms(NamedTuple):
    """Type-free reward parts at one period: wage[a] = exp(x_a . beta_a) / 1000 (S,) or None, and
    nonpec_t (A, S) = z_a . c_a without the type dummies, action-major (each action a contiguous
    row)."""

    wage: tuple[np.ndarray | None, ...]
    nonpec_t: np.ndarray


class KWReward:
    """The KW97-extended reward as a function of theta (63,), evaluated per (period, type).

    Each alternative's terms are split into state covariates (held in a `Design`) and the type
    dummies type_1..3 (constant within a type), so one design serves all four types: the wage of
    type k is exp(x . beta + beta_type_k) / 1000 and the non-pecuniary part z . c + c_type_k.
    """

    def __init__(self, params: KWParams) -> None:
        self.num_params = len(params.theta)
        self.wage_idx: list[np.ndarray | None] = []
        self.wage_cov: list[tuple[str, ...]] = []
        self.wage_type: list[np.ndarray] = []  # (4,) theta index of type_k's term, -1: none
        self.nonpec_idx: list[np.ndarray] = []
        self.nonpec_cov: list[tuple[str, ...]] = []
        self.nonpec_type: list[np.ndarray] = []
        for a, name in enumerate(ACTIONS):
            wage = params.terms.get(f"wage_{name}", ()) if a in OCCUPATIONS else ()
            nonpec = params.terms[f"nonpec_{name}"]
            for terms, idx, cov, typ in (
                (wage, self.wage_idx, self.wage_cov, self.wage_type),
                (nonpec, self.nonpec_idx, self.nonpec_cov, self.nonpec_type),
            ):
                plain = [(i, c) for i, c in terms if not _is_type(c)]
                idx.append(np.array([i for i, _ in plain], dtype=int))
                cov.append(tuple(c for _, c in plain))
                t = np.full(NUM_TYPES, -1)
                for i, c in terms:
                    if _is_type(c):
                        t[int(c.removeprefix("type_"))] = i
                typ.append(t)
            if a not in OCCUPATIONS:
                self.wage_idx[-1] = None

    def design(self, states: np.ndarray, period: int, dtype=np.float64) -> Design:
        """Covariate matrices of core states (S, 5) at `period` (shared by all types)."""
        cache: dict[str, np.ndarray] = {}

        def cols(names: tuple[str, ...]) -> np.ndarray:
            out = np.empty((len(names), len(states)), dtype=dtype)
            for j, c in enumerate(names):
                if c not in cache:
                    cache[c] = covariate(c, states, period).astype(dtype)
                out[j] = cache[c]
            return out

        wage_x = tuple(
            cols(self.wage_cov[a]) if self.wage_idx[a] is not None else None
            for a in range(NUM_ACTIONS)
        )
        nonpec_z = tuple(cols(self.nonpec_cov[a]) for a in range(NUM_ACTIONS))
        return Design(wage_x, nonpec_z)

    @staticmethod
    def _type_term(theta: np.ndarray, type_idx: np.ndarray, type_id: int) -> float:
        i = type_idx[type_id]
        return float(theta[i]) if i >= 0 else 0.0

    def base_terms(self, theta: np.ndarray, design: Design) -> BaseTerms:
        """The type-free parts of the reward at one period (one exp per work action)."""
        z0 = design.nonpec_z[0]
        nonpec_t = np.empty((NUM_ACTIONS, z0.shape[1]), dtype=z0.dtype)
        wage: list[np.ndarray | None] = []
        for a in range(NUM_ACTIONS):
            nonpec_t[a] = theta[self.nonpec_idx[a]].astype(z0.dtype) @ design.nonpec_z[a]
            x = design.wage_x[a]
            if x is None:
                wage.append(None)
                continue
            lin = theta[self.wage_idx[a]].astype(x.dtype) @ x
            lin -= x.dtype.type(np.log(1000.0))
            wage.append(np.exp(lin, out=lin))
        return BaseTerms(tuple(wage), nonpec_t)

    def wages(
        self, theta: np.ndarray, design: Design, type_id: int, base: BaseTerms | None = None
    ) -> list[np.ndarray | None]:
        """wage[a] = exp(x_a . beta_a + beta_a,type) / 1000, (S,) per work action (None else)."""
        base = self.base_terms(theta, design) if base is None else base
        out: list[np.ndarray | None] = []
        for a in range(NUM_ACTIONS):
            w = base.wage[a]
            if w is None:
                out.append(None)
            else:
                shift = self._type_term(theta, self.wage_type[a], type_id)
                out.append(w if shift == 0.0 else w * w.dtype.type(np.exp(shift)))
        return out

    def values(
        self,
        theta: np.ndarray,
        design: Design,
        type_id: int,
        wages: list[np.ndarray | None] | None = None,
        base: BaseTerms | None = None,
    ) -> np.ndarray:
        """r_theta(s, a), (S, A) in thousands of dollars (a view of `values_t`)."""
        return self.values_t(theta, design, type_id, wages, base).T

    def values_t(
        self,
        theta: np.ndarray,
        design: Design,
        type_id: int,
        wages: list[np.ndarray | None] | None = None,
        base: BaseTerms | None = None,
    ) -> np.ndarray:
        """r_theta(s, a) action-major, (A, S) contiguous: what the backward pass works on."""
        base = self.base_terms(theta, design) if base is None else base
        wages = self.wages(theta, design, type_id, base) if wages is None else wages
        dtype = base.nonpec_t.dtype
        offset = [self._type_term(theta, self.nonpec_type[a], type_id) for a in range(NUM_ACTIONS)]
        r = base.nonpec_t + np.asarray(offset, dtype=dtype)[:, None]
        for a in range(NUM_ACTIONS):
            if wages[a] is not None:
                r[a] += wages[a]
        return r

    def contract_t(
        self,
        theta: np.ndarray,
        design: Design,
        type_id: int,
        weights: np.ndarray,
        wages: list[np.ndarray | None] | None = None,
    ) -> np.ndarray:
        """sum_a weights[s, a] * d r(s, a) / d theta, parameter-major (d, S); weights (S, A)."""
        wages = self.wages(theta, design, type_id) if wages is None else wages
        dtype = design.nonpec_z[0].dtype
        out = np.zeros((self.num_params, len(weights)), dtype=dtype)
        for a in range(NUM_ACTIONS):
            w = np.ascontiguousarray(weights[:, a], dtype=dtype)
            out[self.nonpec_idx[a]] += design.nonpec_z[a] * w
            if self.nonpec_type[a][type_id] >= 0:
                out[self.nonpec_type[a][type_id]] += w
            if wages[a] is not None:
                ww = w * wages[a]
                out[self.wage_idx[a]] += design.wage_x[a] * ww
                if self.wage_type[a][type_id] >= 0:
                    out[self.wage_type[a][type_id]] += ww
        return out

    def contract(
        self,
        theta: np.ndarray,
        design: Design,
        type_id: int,
        weights: np.ndarray,
        wages: list[np.ndarray | None] | None = None,
    ) -> np.ndarray:
        """sum_a weights[s, a] * d r(s, a) / d theta, (S, d): e.g. E_{a ~ pi}[grad r] (Eq. 4)."""
        return self.contract_t(theta, design, type_id, weights, wages).T

    def jacobian(self, theta: np.ndarray, design: Design, type_id: int) -> np.ndarray:
        """d r(s, a) / d theta, (S, A, d) dense (small problems and tests)."""
        eye = np.eye(NUM_ACTIONS)
        n = design.nonpec_z[0].shape[1]
        return np.stack(
            [
                self.contract(theta, design, type_id, np.broadcast_to(eye[a], (n, NUM_ACTIONS)))
                for a in range(NUM_ACTIONS)
            ],
            axis=1,
        )

    def directional(
        self, theta: np.ndarray, design: Design, type_id: int, direction: np.ndarray
    ) -> np.ndarray:
        """(d r(s, a) / d theta) . direction, (S, A): the reward change along `direction`."""
        wages = self.wages(theta, design, type_id)
        dtype = design.nonpec_z[0].dtype
        out = np.empty((design.nonpec_z[0].shape[1], NUM_ACTIONS), dtype=dtype)
        for a in range(NUM_ACTIONS):
            out[:, a] = direction[self.nonpec_idx[a]].astype(dtype) @ design.nonpec_z[a]
            out[:, a] += self._type_term(direction, self.nonpec_type[a], type_id)
            if wages[a] is not None:
                lin = direction[self.wage_idx[a]].astype(dtype) @ design.wage_x[a]
                lin += self._type_term(direction, self.wage_type[a], type_id)
                out[:, a] += wages[a] * lin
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
