"""Keane-Wolpin flow rewards r_theta(s, a) and their exact Jacobian d r / d theta.

Work (white collar, blue collar, military): r = wage + c_a . z_a(s) with wage = exp(x_a(s) . beta_a)
/ 1000 (thousands of dollars); school and home: r = c_a . z_a(s). The reward is nonlinear in theta
through the wage, so d r / d theta = wage * x_a for log-wage coefficients and z_a for the others
(the reward gradient Theorem 1 needs). Covariates are functions of (core state, period, type).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import NamedTuple

import numpy as np

from gac.envs.kw.fast_exp import exp_into
from gac.envs.kw.params import ACTIONS, NUM_ACTIONS, NUM_TYPES, OCCUPATIONS, SCHOOL, KWParams
from gac.envs.kw.states import E_BC, E_MIL, E_WC, LAG, SCHOOLING

DESIGN_CHUNK = 8192  # states per block of the design products (rows + weights ~ 3 MB, in cache)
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
    return covariate_numerator(name, states, period) / covariate_divisor(name)


def covariate_divisor(name: str) -> float:
    """The covariate is its numerator (an integer for every state) over this constant: 100 for
    the squared experiences (exp^2 / 100), 1 for the rest."""
    return 100.0 if name.endswith("_square") else 1.0


def covariate_numerator(name: str, states: np.ndarray, period: int) -> np.ndarray:
    """`covariate` times `covariate_divisor`, (S,) float64 (integer-valued for the KW97 terms)."""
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
            return e**2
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
    distinct state-dependent covariate's numerator once (`KWReward.row_names`, one contiguous
    row each; covariate j = rows[j] / divisors[j]) and `constants` (C,) the period-constant
    covariates (`KWReward.constant_names`). The numerators are stored as float32 when that is
    exact (integers below 2^24, as every KW97 covariate's is: half the memory of the cached
    designs, 1.3 GB at T = 50), else in `dtype`, the precision every product is computed in.
    Every alternative's linear index is one small matrix product with `rows`, taken a block of
    states at a time (`blocks`)."""

    rows: np.ndarray
    divisors: np.ndarray
    constants: np.ndarray
    dtype: np.dtype

    @property
    def num_states(self) -> int:
        return self.rows.shape[1]

    def row(self, j: int) -> np.ndarray:
        """Covariate j at every state, (S,) in `dtype`."""
        return self.rows[j].astype(self.dtype) / self.dtype.type(self.divisors[j])

    def blocks(self, chunk: int | None = None) -> Iterator[tuple[int, int, np.ndarray]]:
        """(lo, hi, numerators of states lo..hi (R, hi - lo) in `dtype`), a cache-sized block
        (`DESIGN_CHUNK` states unless `chunk`) at a time."""
        chunk = DESIGN_CHUNK if chunk is None else chunk
        for lo in range(0, self.num_states, chunk):
            hi = min(self.num_states, lo + chunk)
            yield lo, hi, self.rows[:, lo:hi].astype(self.dtype, copy=False)


def _compact(numerators: np.ndarray) -> np.ndarray:
    """The numerators as float32 when every value is exactly a float32 (as integers of
    magnitude below 2^24 are), else unchanged."""
    if numerators.size and np.abs(numerators).max() < 2**24:
        as32 = numerators.astype(np.float32)
        if np.array_equal(as32, numerators):
            return as32
    return numerators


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
        coef = np.zeros((NUM_ACTIONS, design.rows.shape[0]))
        np.add.at(coef, (self.action[on_row], self.row[on_row]), v[on_row])
        const = np.zeros(NUM_ACTIONS)
        values = design.constants[self.const[~on_row]].astype(np.float64)
        np.add.at(const, self.action[~on_row], v[~on_row] * values)
        return coef, const

    def add_weighted_sums(
        self, design: Design, per_row: np.ndarray, totals: np.ndarray, out: np.ndarray
    ) -> None:
        """out[theta_i] += sum_s weights[a_i, s] * covariate_i(s) for every term i, from the
        weights' products with the design rows, per_row (A, R) = weights @ rows.T, and their
        totals (A,) = weights.sum(axis=1) (weights (A, S) action-major)."""
        on_row = self.row >= 0
        np.add.at(out, self.theta[on_row], per_row[self.action[on_row], self.row[on_row]])
        values = design.constants[self.const[~on_row]].astype(np.float64)
        np.add.at(out, self.theta[~on_row], totals[self.action[~on_row]] * values)

    def covariate_row(self, design: Design, i: int) -> np.ndarray | float:
        """Term i's covariate over the states (S,), or its period constant."""
        return design.row(self.row[i]) if self.row[i] >= 0 else design.constants[self.const[i]]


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

        def row_set(cov_lists: list[tuple[str, ...]]) -> dict[str, None]:
            flat = [c for cov in cov_lists for c in cov if c not in PERIOD_CONSTANTS]
            return dict.fromkeys(_SAME_ROW.get(c, c) for c in flat)

        wage_rows, nonpec_rows = row_set(self.wage_cov), row_set(self.nonpec_cov)
        # rows ordered wage-only, shared, non-pecuniary-only: each kind's rows are then one
        # contiguous slice, and its products skip the other kind's rows
        shared = [c for c in wage_rows if c in nonpec_rows]
        self.row_names = tuple(
            [c for c in wage_rows if c not in nonpec_rows]
            + shared
            + [c for c in nonpec_rows if c not in wage_rows]
        )
        n_wage_only = len(wage_rows) - len(shared)
        self.wage_rows = slice(0, len(wage_rows))
        self.nonpec_rows = slice(n_wage_only, len(self.row_names))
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
        rows = np.empty((len(self.row_names), len(states)))
        for j, c in enumerate(self.row_names):
            rows[j] = covariate_numerator(c, states, period)
        divisors = np.array([covariate_divisor(c) for c in self.row_names])
        if np.dtype(dtype) != np.float64:
            rows = rows.astype(dtype)
        constants = np.array([period_constant(c, period) for c in self.constant_names], dtype)
        return Design(_compact(rows), divisors, constants, np.dtype(dtype))

    @staticmethod
    def _type_term(theta: np.ndarray, type_idx: np.ndarray, type_id: int) -> float:
        i = type_idx[type_id]
        return float(theta[i]) if i >= 0 else 0.0

    def linear_indices(self, vec: np.ndarray, design: Design) -> tuple[np.ndarray, np.ndarray]:
        """Type-free linear indices for the parameter vector `vec`: non-pecuniary z_a . c_a
        (A, S) and log-wage x_a . beta_a (len(work_actions), S), one product each over its own
        slice of the design rows, a block of states at a time."""
        dt = design.dtype
        coef_n, const_n = self._nonpec_coefficients(vec, design)
        coef_w, const_w = self._wage_coefficients(vec, design)
        nonpec_t = np.empty((NUM_ACTIONS, design.num_states), dt)
        lin = np.empty((len(self.work_actions), design.num_states), dt)
        for lo, hi, rows in design.blocks():
            np.matmul(coef_n, rows[self.nonpec_rows], out=nonpec_t[:, lo:hi])
            np.matmul(coef_w, rows[self.wage_rows], out=lin[:, lo:hi])
        nonpec_t += const_n[:, None]
        lin += const_w[:, None]
        return nonpec_t, lin

    def _nonpec_coefficients(
        self, vec: np.ndarray, design: Design
    ) -> tuple[np.ndarray, np.ndarray]:
        """(C (A, R_nonpec), c0 (A,)) in the design's dtype, the divisors folded in: the
        non-pecuniary index is C @ rows[nonpec_rows] + c0."""
        coef, const = self.nonpec_terms.coefficients(vec, design)
        coef = coef[:, self.nonpec_rows] / design.divisors[self.nonpec_rows]
        return coef.astype(design.dtype), const.astype(design.dtype)

    def _wage_coefficients(self, vec: np.ndarray, design: Design) -> tuple[np.ndarray, np.ndarray]:
        """(C (W, R_wage), c0 (W,)) in the design's dtype, the divisors folded in: the log-wage
        index of the work actions is C @ rows[wage_rows] + c0."""
        work = list(self.work_actions)
        coef, const = self.wage_terms.coefficients(vec, design)
        coef = coef[work][:, self.wage_rows] / design.divisors[self.wage_rows]
        return coef.astype(design.dtype), const[work].astype(design.dtype)

    def base_terms(self, theta: np.ndarray, design: Design) -> BaseTerms:
        """The type-free parts of the reward at one period (one exp per work action)."""
        nonpec_t, lin = self.linear_indices(theta, design)
        lin -= lin.dtype.type(np.log(1000.0))
        exp_into(lin)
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
        dtype = design.dtype
        out = np.zeros((self.num_params, len(weights)), dtype=dtype)
        w = [np.ascontiguousarray(weights[:, a], dtype=dtype) for a in range(NUM_ACTIONS)]
        ww = [None if wages[a] is None else w[a] * wages[a] for a in range(NUM_ACTIONS)]
        rows: dict[int, np.ndarray] = {}  # each covariate row converted once per call
        for terms, per_action in ((self.nonpec_terms, w), (self.wage_terms, ww)):
            for i in range(len(terms.theta)):
                j = terms.row[i]
                if j >= 0 and j not in rows:
                    rows[j] = design.row(j)
                cov = rows[j] if j >= 0 else design.constants[terms.const[i]]
                out[terms.theta[i]] += cov * per_action[terms.action[i]]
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
        wages: tuple[np.ndarray | None, ...] | None = None,
    ) -> np.ndarray:
        """sum_{tau, a, s} weights(tau, a, s) d r_tau(s, a) / d theta, (d,) float64; weights
        action-major (n_types, A, S); `wages`: the period's type-free wages (`BaseTerms.wage`,
        e.g. kept by the solve), computed here when not given. One pass over the design rows,
        a block of states at a time (`GradientSums`)."""
        sums = GradientSums(self, theta, design, weights.shape[0], wages)
        for lo, hi, rows in design.blocks():
            sums.add(weights[:, :, lo:hi], rows, lo, hi)
        return sums.total()

    def jacobian(self, theta: np.ndarray, design: Design, type_id: int) -> np.ndarray:
        """d r(s, a) / d theta, (S, A, d) dense (small problems and tests)."""
        eye = np.eye(NUM_ACTIONS)
        n = design.num_states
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


class GradientSums:
    """The accumulator of `KWReward.gradient_sum` over blocks of states of one period: feed it
    each block's weights (n_types, A, hi - lo) with the block's design numerators
    (`Design.blocks`), then `total()`. Types share the covariates, so a block's weights are
    summed over types first (a wage weight scaled by the type's exp(beta_type)); then one product
    per kind with its own rows, (A, S) x (S, R_nonpec) and (W, S) x (S, R_wage): O(R S) flops, no
    (d, S) temporaries, and the wages (unless given) and both products see each block of rows
    while it is in cache. A caller that computes the weights blockwise (the occupancy pass's
    flows) adds each block while it is in cache too."""

    def __init__(
        self,
        reward: KWReward,
        theta: np.ndarray,
        design: Design,
        num_types: int,
        wages: tuple[np.ndarray | None, ...] | None = None,
    ) -> None:
        self.reward, self.design, self.wages = reward, design, wages
        self.theta = np.asarray(theta, dtype=np.float64)
        self.work = list(reward.work_actions)
        idx = np.stack(reward.wage_type, axis=1)  # (n_types, A): theta index of type dummies
        self.wage_shift = np.exp(np.where(idx >= 0, self.theta[np.maximum(idx, 0)], 0.0))
        self.coef, self.const = reward._wage_coefficients(self.theta, design)
        sl_n, sl_w, n_work = reward.nonpec_rows, reward.wage_rows, len(self.work)
        self.nonpec_sums = np.zeros((NUM_ACTIONS, sl_n.stop - sl_n.start))  # w @ numerators.T
        self.wage_sums = np.zeros((n_work, sl_w.stop - sl_w.start))
        self.totals = np.zeros(NUM_ACTIONS + n_work)
        self.type_totals = np.zeros((num_types, NUM_ACTIONS))
        self.wage_type_totals = np.zeros((num_types, n_work))
        self._stacked = np.empty((NUM_ACTIONS + n_work, min(DESIGN_CHUNK, design.num_states)))
        self._ones = np.ones(min(DESIGN_CHUNK, design.num_states))

    def add(self, w: np.ndarray, rows: np.ndarray, lo: int, hi: int) -> None:
        """Accumulate the weights w (n_types, A, hi - lo) of states lo..hi, whose design
        numerators (R, hi - lo) are `rows`."""
        dt, r = self.design.dtype, self.reward
        if self._stacked.shape[1] < hi - lo:
            self._stacked = np.empty((self._stacked.shape[0], hi - lo))
        st = self._stacked[:, : hi - lo]
        if self.wages is None:  # the wages of these states, as `base_terms` computes them
            wage = self.coef @ rows[r.wage_rows]
            wage += self.const[:, None]
            wage -= dt.type(np.log(1000.0))
            exp_into(wage)
        else:
            wage = np.stack([self.wages[a][lo:hi] for a in self.work])
        wage = wage.astype(np.float64, copy=False)
        np.sum(w, axis=0, out=st[:NUM_ACTIONS])  # non-pecuniary weights
        n_types = w.shape[0]
        if self._ones.size < hi - lo:
            self._ones = np.ones(hi - lo)
        # sum over the states of every (type, action) row: a matrix-vector product, faster
        # than a reduction over the last axis (the block's rows are strided views)
        self.type_totals += (w.reshape(n_types * NUM_ACTIONS, -1) @ self._ones[: hi - lo]).reshape(
            n_types, NUM_ACTIONS
        )
        for row, a in enumerate(self.work):
            shifted = self.wage_shift[:, a] @ w[:, a, :]
            np.multiply(shifted, wage[row], out=st[NUM_ACTIONS + row])
            self.wage_type_totals[:, row] += w[:, a, :] @ wage[row]
        st_dt = st.astype(dt, copy=False)
        self.nonpec_sums += st_dt[:NUM_ACTIONS] @ rows[r.nonpec_rows].T
        self.wage_sums += st_dt[NUM_ACTIONS:] @ rows[r.wage_rows].T
        self.totals += st.sum(axis=1)

    def total(self) -> np.ndarray:
        """sum_{tau, a, s} w(tau, a, s) d r_tau(s, a) / d theta over the blocks added, (d,)."""
        r, design = self.reward, self.design
        sl_n, sl_w = r.nonpec_rows, r.wage_rows
        n_rows = design.rows.shape[0]
        out = np.zeros(r.num_params)
        per_row = np.zeros((NUM_ACTIONS, n_rows))  # weights @ covariates.T, per kind
        per_row[:, sl_n] = self.nonpec_sums / design.divisors[sl_n]
        r.nonpec_terms.add_weighted_sums(design, per_row, self.totals[:NUM_ACTIONS], out)
        per_row = np.zeros((NUM_ACTIONS, n_rows))
        per_row[self.work, sl_w] = self.wage_sums / design.divisors[sl_w]
        wage_totals = np.zeros(NUM_ACTIONS)
        wage_totals[self.work] = self.totals[NUM_ACTIONS:]
        r.wage_terms.add_weighted_sums(design, per_row, wage_totals, out)
        for row, a in enumerate(self.work):
            shifted = self.wage_shift[:, a] * self.wage_type_totals[:, row]
            _add_type_terms(out, r.wage_type[a], shifted)
        for a in range(NUM_ACTIONS):
            _add_type_terms(out, r.nonpec_type[a], self.type_totals[:, a])
        return out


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
