"""The tabular MDP type: validated sparse transitions, initial distribution, discount, horizon.

Conventions (the paper's Section 2): states x in [0, S), actions a in [0, A); state-actions are
flattened as `x * A + a`; `P[(x, a), x'] = P(x' | x, a)` is stored as a CSR matrix of shape (S*A, S).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from gac.tabular.linalg import TORCH_MIN_COLUMNS, TORCH_MIN_NNZ, SparseProduct

ROW_SUM_TOL = 1e-8


class TabularMDP:
    """A discrete MDP without its reward (the paper's "domain") plus discount and horizon.

    Args:
        transitions: dense `(S, A, S)` array with `transitions[x, a, x'] = P(x'|x, a)`, or a
            scipy.sparse matrix of shape `(S*A, S)` (rows ordered `x * A + a`).
        initial: `(S,)` initial state distribution P_0.
        gamma: discount in [0, 1]; must be < 1 for an infinite-horizon MDP.
        horizon: None for infinite horizon, else T >= 0 (T environment steps, T + 1 decisions).

    Raises:
        ValueError: naming the problem (shapes, negative entries, rows not summing to 1, gamma).
    """

    def __init__(
        self,
        transitions: np.ndarray | sp.spmatrix | sp.sparray,
        initial: np.ndarray,
        gamma: float,
        horizon: int | None = None,
    ) -> None:
        initial = np.asarray(initial, dtype=np.float64)
        if initial.ndim != 1:
            raise ValueError(f"initial must be a 1-D (S,) array, got shape {initial.shape}")
        num_states = initial.shape[0]
        if num_states == 0:
            raise ValueError("the MDP has no states (initial has length 0)")

        if sp.issparse(transitions):
            matrix = sp.csr_matrix(transitions, dtype=np.float64, copy=True)  # never mutate input
            rows, cols = matrix.shape
            if cols != num_states:
                raise ValueError(
                    f"sparse transitions must have shape (S*A, S) with S={num_states} "
                    f"(from initial), got {matrix.shape}"
                )
            if rows == 0 or rows % num_states:
                raise ValueError(
                    f"sparse transitions have {rows} rows, not a positive multiple of S={num_states}"
                )
            num_actions = rows // num_states
        else:
            dense = np.asarray(transitions, dtype=np.float64)
            if dense.ndim != 3 or dense.shape[0] != dense.shape[2]:
                raise ValueError(f"dense transitions must have shape (S, A, S), got {dense.shape}")
            if dense.shape[0] != num_states:
                raise ValueError(
                    f"transitions have {dense.shape[0]} states but initial has {num_states}"
                )
            if dense.shape[1] == 0:
                raise ValueError("the MDP has no actions (transitions.shape[1] == 0)")
            num_actions = dense.shape[1]
            matrix = sp.csr_matrix(dense.reshape(num_states * num_actions, num_states))

        matrix.eliminate_zeros()
        matrix.sort_indices()
        if matrix.nnz and not np.all(np.isfinite(matrix.data)):
            raise ValueError("transitions contain NaN or infinite entries")
        if matrix.nnz and matrix.data.min() < 0:
            raise ValueError(f"transitions contain negative entries (min {matrix.data.min():.3g})")
        row_sums = np.asarray(matrix.sum(axis=1)).ravel()
        bad = np.flatnonzero(np.abs(row_sums - 1.0) > ROW_SUM_TOL)
        if bad.size:
            x, a = divmod(int(bad[0]), num_actions)
            raise ValueError(
                f"transition rows must sum to 1: {bad.size} row(s) do not, e.g. P(.|x={x}, a={a}) "
                f"sums to {row_sums[bad[0]]:.10g}"
            )
        if not np.all(np.isfinite(initial)) or initial.min() < 0:
            raise ValueError("initial distribution has negative or non-finite entries")
        if abs(initial.sum() - 1.0) > ROW_SUM_TOL:
            raise ValueError(f"initial distribution must sum to 1, sums to {initial.sum():.10g}")
        gamma = float(gamma)
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {gamma}")
        if horizon is None:
            if gamma >= 1.0:
                raise ValueError("an infinite-horizon MDP (horizon=None) needs gamma < 1")
        else:
            if int(horizon) != horizon or horizon < 0:
                raise ValueError(f"horizon must be a non-negative integer or None, got {horizon!r}")
            horizon = int(horizon)

        self.P = matrix
        self._wide_product: SparseProduct | None = None  # next_expectation's, built on first use
        self.initial = initial
        self.gamma = gamma
        self.horizon = horizon
        self.num_states = num_states
        self.num_actions = num_actions

    @property
    def finite(self) -> bool:
        """True for a finite-horizon MDP."""
        return self.horizon is not None

    def next_expectation(self, state_values: np.ndarray) -> np.ndarray:
        """E_{x' ~ P(.|x, a)}[v(x')] for `v` of shape (S, ...); returns (S, A, ...). Many
        columns at once (a Q-gradient's d) go through `gac.tabular.linalg.SparseProduct`'s
        column blocks, built once per MDP (64 columns on the tabular bench's 1e6 state-actions:
        1.6-2.1 s against scipy's 2.9-5.2 s, the same numbers)."""
        flat = state_values.reshape(self.num_states, -1)
        if flat.shape[1] >= TORCH_MIN_COLUMNS and self.P.nnz >= TORCH_MIN_NNZ:
            if self._wide_product is None:
                self._wide_product = SparseProduct(self.P)
            out = self._wide_product @ flat
        else:
            out = self.P @ flat
        return np.asarray(out).reshape(self.num_states, self.num_actions, *state_values.shape[1:])

    def __getstate__(self) -> dict:
        """Pickled (or deep-copied) without the cached product: it is rebuilt on first use."""
        return {**self.__dict__, "_wide_product": None}

    def policy_matrix(self, policy: np.ndarray) -> sp.csr_matrix:
        """The (S, S*A) sparse matrix Pi with Pi[x, x*A + a] = pi(a|x)."""
        check_policy(policy, self.num_states, self.num_actions)
        S, A = self.num_states, self.num_actions
        indptr = np.arange(0, S * A + 1, A)
        indices = np.arange(S * A)
        return sp.csr_matrix(
            (policy.reshape(-1).astype(np.float64), indices, indptr), shape=(S, S * A)
        )

    def state_transition(self, policy: np.ndarray) -> sp.csr_matrix:
        """M_pi = Pi P, the (S, S) state-to-state chain under a stationary policy."""
        return (self.policy_matrix(policy) @ self.P).tocsr()

    def __repr__(self) -> str:
        horizon = "inf" if self.horizon is None else self.horizon
        return (
            f"TabularMDP(S={self.num_states}, A={self.num_actions}, gamma={self.gamma}, "
            f"horizon={horizon}, nnz={self.P.nnz})"
        )


def check_policy(policy: np.ndarray, num_states: int, num_actions: int, tol: float = 1e-6) -> None:
    """Raise ValueError unless `policy` is a row-stochastic (S, A) array."""
    if policy.shape != (num_states, num_actions):
        raise ValueError(
            f"policy must have shape (S, A)=({num_states}, {num_actions}), got {policy.shape}"
        )
    if policy.min() < -tol or np.abs(policy.sum(axis=1) - 1).max() > tol:
        raise ValueError("policy rows must be probability distributions over actions")
