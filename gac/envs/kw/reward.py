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


# Covariates constant within a period (a scalar per period, no per-state row in a Design), and
# covariates that are the same function of the state under two names (one row serves both).
PERIOD_CONSTANTS = ("constant", "period", "is_minor", "is_young_adult", "is_adult")
_SAME_ROW = {"common_hs_graduate": "hs_graduate", "common_co_graduate": "co_graduate"}


def period_constant(name: str, period: int) -> float:
    """Value of a period-constant covariate (`PERIOD_CONSTANTS`) at `period`."""
    values = {
        "constant": 1.0,
        "period": float(period),
        "is_minor": float(period < 2),
        "is_young_adult": float(2 <= period <= 4),
        "is_adult": float(period >= 5),
    }
    return values[name]


def covariate(name: str, states: np.ndarray, period: int) -> np.ndarray:
    """Covariate `name` (as in the parameter tables) of core states (S, 5) -> (S,) float64.

    Type covariates (`type_k`) are constant within a type and handled by `KWReward` directly.
    """
    if name in PERIOD_CONSTANTS:
        return np.full(len(states), period_constant(name, period))
    school = states[:, SCHOOLING]
    lag = states[:, LAG]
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
    """Type-free covariates of a set of states at one period, compact: `rows` (R, S) holds each
    distinct state-dependent covariate once (`KWReward.row_names`, one contiguous row each) and
    `constants` (C,) the period-constant ones (`KWReward.constant_names`). Every alternative's
    linear index is then one small matrix product with `rows`."""

    rows: np.ndarray
    constants: np.ndarray


class Terms(NamedTuple):
    """The plain (non-type) terms of one kind (wage or non-pecuniary), one entry per term:
    its action, theta index, design row (-1: a period constant) and constant index (-1: a row)."""

    action: np.ndarray
    theta: np.ndarray
    row: np.ndarray
    const: np.ndarray

    def coefficients(self, vec: np.ndarray, design: Design) -> tuple[np.ndarray, np.ndarray]:
        """(C (A, R), c0 (A,)): the linear index of every action is C @ rows + c0 for the
        parameter vector `vec` (theta or a direction)."""
        v = np.asarray(vec, dtype=np.float64)[self.theta]
        on_row = self.row >= 0
        coef = np.zeros((NUM_ACTIONS, len(design.rows)))
        np.add.at(coef, (self.action[on_row], self.row[on_row]), v[on_row])
        const = np.zeros(NUM_ACTIONS)
        values = design.constants[self.const[~on_row]].astype(np.float64)
        np.add.at(const, self.action[~on_row], v[~on_row] * values)
        return coef, const

    def weighted_sums(self, design: Design, weights: np.ndarray, out: np.ndarray) -> None:
        """out[theta_i] += sum_s weights[a_i, s] * covariate_i(s) for every term i; weights
        (A, S) action-major. One (A, S) x (S, R) product and the row totals."""
        dt = design.rows.dtype
        per_row = weights.astype(dt, copy=False) @ design.rows.T  # (A, R)
        totals = weights.sum(axis=1)  # (A,)
        on_row = self.row >= 0
        np.add.at(out, self.theta[on_row], per_row[self.action[on_row], self.row[on_row]])
        values = design.constants[self.const[~on_row]].astype(np.float64)
        np.add.at(out, self.theta[~on_row], totals[self.action[~on_row]] * values)

    def covariate_row(self, design: Design, i: int) -> np.ndarray | float:
        """Term i's covariate over the states (S,), or its period constant."""
        return design.rows[self.row[i]] if self.row[i] >= 0 else design.constants[self.const[i]]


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
        covs = [c for cov in self.wage_cov + self.nonpec_cov for c in cov]
        self.row_names = tuple(
            dict.fromkeys(_SAME_ROW.get(c, c) for c in covs if c not in PERIOD_CONSTANTS)
        )
        self.constant_names = tuple(dict.fromkeys(c for c in covs if c in PERIOD_CONSTANTS))
        self.wage_terms = self._terms(self.wage_idx, self.wage_cov)
        self.nonpec_terms = self._terms(self.nonpec_idx, self.nonpec_cov)
        self.work_actions = tuple(a for a in range(NUM_ACTIONS) if self.wage_idx[a] is not None)

    def _terms(self, idx: list[np.ndarray | None], cov: list[tuple[str, ...]]) -> Terms:
        rows, consts, actions, thetas = [], [], [], []
        for a in range(NUM_ACTIONS):
            if idx[a] is None:
                continue
            for i, c in zip(idx[a], cov[a], strict=True):
                actions.append(a)
                thetas.append(int(i))
                const = c in PERIOD_CONSTANTS
                rows.append(-1 if const else self.row_names.index(_SAME_ROW.get(c, c)))
                consts.append(self.constant_names.index(c) if const else -1)
        return Terms(*(np.array(x, dtype=np.intp) for x in (actions, thetas, rows, consts)))

    def design(self, states: np.ndarray, period: int, dtype=np.float64) -> Design:
        """The compact covariates of core states (S, 5) at `period` (shared by all types)."""
        rows = np.empty((len(self.row_names), len(states)), dtype=dtype)
        for j, c in enumerate(self.row_names):
            rows[j] = covariate(c, states, period)
        constants = np.array([period_constant(c, period) for c in self.constant_names], dtype)
        return Design(rows, constants)

    @staticmethod
    def _type_term(theta: np.ndarray, type_idx: np.ndarray, type_id: int) -> float:
        i = type_idx[type_id]
        return float(theta[i]) if i >= 0 else 0.0

    def linear_indices(self, vec: np.ndarray, design: Design) -> tuple[np.ndarray, np.ndarray]:
        """Type-free linear indices for the parameter vector `vec`: non-pecuniary z_a . c_a
        (A, S) and log-wage x_a . beta_a (len(work_actions), S), one product each."""
        dt = design.rows.dtype
        coef, const = self.nonpec_terms.coefficients(vec, design)
        nonpec_t = coef.astype(dt) @ design.rows
        nonpec_t += const.astype(dt)[:, None]
        work = list(self.work_actions)
        coef, const = self.wage_terms.coefficients(vec, design)
        lin = coef[work].astype(dt) @ design.rows
        lin += const[work].astype(dt)[:, None]
        return nonpec_t, lin

    def base_terms(self, theta: np.ndarray, design: Design) -> BaseTerms:
        """The type-free parts of the reward at one period (one exp per work action)."""
        nonpec_t, lin = self.linear_indices(theta, design)
        lin -= lin.dtype.type(np.log(1000.0))
        np.exp(lin, out=lin)
        wage: list[np.ndarray | None] = [None] * NUM_ACTIONS
        for row, a in enumerate(self.work_actions):
            wage[a] = lin[row]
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
        dtype = design.rows.dtype
        out = np.zeros((self.num_params, len(weights)), dtype=dtype)
        w = [np.ascontiguousarray(weights[:, a], dtype=dtype) for a in range(NUM_ACTIONS)]
        ww = [None if wages[a] is None else w[a] * wages[a] for a in range(NUM_ACTIONS)]
        for terms, per_action in ((self.nonpec_terms, w), (self.wage_terms, ww)):
            for i in range(len(terms.theta)):
                out[terms.theta[i]] += terms.covariate_row(design, i) * per_action[terms.action[i]]
        for a in range(NUM_ACTIONS):
            if self.nonpec_type[a][type_id] >= 0:
                out[self.nonpec_type[a][type_id]] += w[a]
            if ww[a] is not None and self.wage_type[a][type_id] >= 0:
                out[self.wage_type[a][type_id]] += ww[a]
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

    def gradient_sum(
        self,
        theta: np.ndarray,
        design: Design,
        weights: np.ndarray,
        base: BaseTerms | None = None,
    ) -> np.ndarray:
        """sum_{tau, a, s} weights(tau, a, s) d r_tau(s, a) / d theta, (d,) float64; weights
        action-major (n_types, A, S). Types share the covariates, so the weights are summed over
        types first (a wage weight scaled by the type's exp(beta_type)); then one (A, S) x (S, R)
        product per kind: O(R S) flops and no (d, S) temporaries."""
        theta = np.asarray(theta, dtype=np.float64)
        base = self.base_terms(theta, design) if base is None else base
        idx = np.stack(self.wage_type, axis=1)  # (n_types, A): theta index of type dummies
        wage_shift = np.exp(np.where(idx >= 0, theta[np.maximum(idx, 0)], 0.0))
        out = np.zeros(self.num_params)
        self.nonpec_terms.weighted_sums(design, weights.sum(axis=0), out)
        type_totals = weights.sum(axis=2)  # (n_types, A)
        wage_w = np.zeros((NUM_ACTIONS, weights.shape[2]))
        for a in self.work_actions:
            wage = base.wage[a].astype(np.float64, copy=False)
            wage_w[a] = (wage_shift[:, a] @ weights[:, a, :]) * wage
            _add_type_terms(out, self.wage_type[a], wage_shift[:, a] * (weights[:, a, :] @ wage))
        self.wage_terms.weighted_sums(design, wage_w, out)
        for a in range(NUM_ACTIONS):
            _add_type_terms(out, self.nonpec_type[a], type_totals[:, a])
        return out

    def jacobian(self, theta: np.ndarray, design: Design, type_id: int) -> np.ndarray:
        """d r(s, a) / d theta, (S, A, d) dense (small problems and tests)."""
        eye = np.eye(NUM_ACTIONS)
        n = design.rows.shape[1]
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
        nonpec_t, lin = self.linear_indices(direction, design)
        out = nonpec_t
        for a in range(NUM_ACTIONS):
            out[a] += self._type_term(direction, self.nonpec_type[a], type_id)
        for row, a in enumerate(self.work_actions):
            lin[row] += self._type_term(direction, self.wage_type[a], type_id)
            out[a] += wages[a] * lin[row]
        return out.T


def _add_type_terms(out: np.ndarray, type_idx: np.ndarray, totals: np.ndarray) -> None:
    """out[type_idx[tau]] += totals[tau] for the types that have a dummy."""
    has = type_idx >= 0
    np.add.at(out, type_idx[has], totals[has])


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
