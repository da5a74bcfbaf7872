"""Linear solves of the discounted chain, (I - gamma M) X = B, for many right-hand sides at once.

M is row-stochastic (M 1 = 1). Small systems use a sparse LU factorisation. Large ones first try
the *extrapolated Neumann series*: X_k = sum_{j<k} Z_j with Z_j = (gamma M)^j B, plus the tail
estimate Z_k / (1 - gamma), which is exact once M^k B has mixed to a constant per column (M's
eigenvalue 1 belongs to the constant vector). Its residual is available for free,
    B - (I - gamma M)(X_k + Z_k / (1 - gamma)) = (Z_{k+1} - gamma Z_k) / (1 - gamma),
so each step costs one sparse-times-dense product and the error falls like (gamma |lambda_2|)^k,
not gamma^k as in plain score iteration. Slowly mixing chains go on to a column-batched BiCGSTAB,
and if that fails, to the LU factorisation.

Blocks of right-hand sides (the d columns of a Q-gradient, `solve_block`) run the series in
*mixed precision*, a classical iterative refinement: the float32 series solves (I - gamma M) D = R
for the float64 residual R, X += D in float64, and R = B - (I - gamma M) X is recomputed in
float64, until every column meets the same float64 residual test as the float64 route (which it
falls back to). Each round gains what float32 allows (M rounded to float32 leaves a residual of
about 1e-6 of B), so two or three rounds reach 1e-12 while most products move half the bytes. A
block's matrix is first given sorted column indices (a product of a block then streams X's rows in
order: measured 1.7x faster than unsorted). Large block products use torch's multi-threaded CSR
kernel when torch has more than one thread, scipy's otherwise.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import torch

DIRECT_MAX_STATES = 400  # LU fill-in on random graphs grows fast; Krylov wins above this
TORCH_MIN_NNZ = 200_000
TORCH_MIN_COLUMNS = 4  # for single vectors scipy's matvec is faster than torch's CSR kernel
NEUMANN_MAX_ITER = 200
REFINE_MIN_COLUMNS = 2  # mixed precision for blocks; single vectors keep the float64 route
REFINE_INNER_TOL = 1e-4  # a float32 round's own residual target, above its rounding floor (~1e-6)
REFINE_MAX_ROUNDS = 6


class SparseProduct:
    """`M @ X` for a CSR matrix and dense X, in float64 (or float32: `dtype=np.float32`); a
    large M times a block runs through torch's threaded CSR kernel when torch has threads."""

    def __init__(self, M: sp.csr_matrix, dtype: type = np.float64) -> None:
        self.M = M.tocsr().astype(dtype, copy=False)
        self.dtype = np.dtype(dtype)
        self.torch_matrix = None
        # torch's CSR kernel only for its threads: on one thread scipy's is faster (sorted
        # float64 0.04 s against torch's 0.09 s for 1e6 nonzeros x 64 columns)
        if self.M.nnz >= TORCH_MIN_NNZ and torch.get_num_threads() > 1:
            with (
                warnings.catch_warnings()
            ):  # torch flags sparse CSR as beta; the kernels are stable
                warnings.filterwarnings("ignore", message="Sparse CSR tensor support is in beta")
                self.torch_matrix = torch.sparse_csr_tensor(
                    torch.from_numpy(self.M.indptr.astype(np.int64)),
                    torch.from_numpy(self.M.indices.astype(np.int64)),
                    torch.from_numpy(self.M.data),
                    size=self.M.shape,
                    check_invariants=False,  # built from a valid scipy CSR matrix
                )

    def __matmul__(self, X: np.ndarray) -> np.ndarray:
        wide = X.ndim == 2 and X.shape[1] >= TORCH_MIN_COLUMNS
        if self.torch_matrix is None or X.dtype != self.dtype or not wide:
            return np.asarray(self.M @ X)
        return self._torch_product(X)

    def _torch_product(self, X: np.ndarray) -> np.ndarray:
        return (self.torch_matrix @ torch.from_numpy(np.ascontiguousarray(X))).numpy()


def solve_discounted(
    M: sp.csr_matrix,
    B: np.ndarray,
    gamma: float,
    tol: float = 1e-12,
    max_iter: int = 1000,
    x0: np.ndarray | None = None,
) -> np.ndarray:
    """Solve (I - gamma M) X = B for X with the shape of B ((S,) or (S, k))."""
    B2 = B.reshape(B.shape[0], -1)
    X0 = None if x0 is None else x0.reshape(B2.shape)
    if M.shape[0] <= DIRECT_MAX_STATES:
        return _direct(M, B2, gamma).reshape(B.shape)
    block = B2.shape[1] >= REFINE_MIN_COLUMNS
    if block and not M.has_sorted_indices:
        M = M.copy()
        M.sort_indices()
    product = SparseProduct(M)
    converged = False
    if block and X0 is None:
        X, converged = _refined_neumann(M, product, B2, gamma, tol)
    if not converged:
        X, converged = _extrapolated_neumann(product, B2, gamma, tol)
    if not converged:
        X, converged = _bicgstab_block(product, B2, gamma, tol, max_iter, X if X0 is None else X0)
        # the recursive residual can drift from the true one: check the true residual once
        true_res = np.linalg.norm(B2 - (X - gamma * (product @ X)), axis=0)
        limit = 100 * tol * np.maximum(np.linalg.norm(B2, axis=0), 1e-300)
        if not converged or np.any(true_res > limit):
            X = _direct(M, B2, gamma)
    return X.reshape(B.shape)


def _refined_neumann(
    M: sp.csr_matrix, product: SparseProduct, B: np.ndarray, gamma: float, tol: float
) -> tuple[np.ndarray, bool]:
    """Iterative refinement (module docstring): float32 series on the float64 residual R,
    X += D, until ||R_j|| <= tol ||B_j|| for every column j. (X, converged)."""
    B = np.asarray(B, dtype=np.float64)
    low = SparseProduct(M, dtype=np.float32)
    limit = tol * np.maximum(np.linalg.norm(B, axis=0), 1e-300)
    X = np.zeros_like(B)
    R = B
    for _ in range(REFINE_MAX_ROUNDS):
        scale = np.maximum(np.abs(R).max(axis=0), 1e-300)  # float32 keeps a tiny residual's digits
        D, converged = _extrapolated_neumann(
            low, (R / scale).astype(np.float32), gamma, REFINE_INNER_TOL, accumulate=np.float64
        )
        if not converged:
            return X, False
        X += D * scale
        R = B - (X - gamma * (product @ X))
        if np.all(np.linalg.norm(R, axis=0) <= limit):
            return X, True
    return X, False


def _extrapolated_neumann(
    product: SparseProduct,
    B: np.ndarray,
    gamma: float,
    tol: float,
    accumulate: type | None = None,
) -> tuple[np.ndarray, bool]:
    """Neumann series with the mixed-tail estimate Z_k / (1 - gamma); see the module docstring.
    The terms Z_j run in B's precision when it is float32 (else float64), the sum X in
    `accumulate` (default: the terms')."""
    dtype = np.float32 if B.dtype == np.float32 else np.float64
    limit = (tol * (1.0 - gamma)) ** 2 * np.maximum(np.einsum("ij,ij->j", B, B), 1e-300)
    X = B.astype(accumulate or dtype, copy=True)  # X_1 = Z_0
    Z = B.astype(dtype, copy=True)
    diff = np.empty_like(Z)
    for _ in range(NEUMANN_MAX_ITER):
        Z_next = product @ Z
        Z_next *= gamma
        np.multiply(Z, gamma, out=diff)
        np.subtract(Z_next, diff, out=diff)  # (1 - gamma) * residual of the estimate
        if np.all(np.einsum("ij,ij->j", diff, diff) <= limit):
            X -= Z
            Z *= 1.0 / (1.0 - gamma)
            X += Z  # X_k + Z_k / (1 - gamma), with X_k = X - Z
            return X, True
        X += Z_next
        Z = Z_next
    return X, False


def _direct(M: sp.csr_matrix, B: np.ndarray, gamma: float) -> np.ndarray:
    A = (sp.identity(M.shape[0], format="csc") - gamma * M.tocsc()).tocsc()
    lu = spla.splu(A)
    return lu.solve(np.ascontiguousarray(B, dtype=np.result_type(B.dtype, np.float64)))


def _bicgstab_block(
    product: SparseProduct,
    B: np.ndarray,
    gamma: float,
    tol: float,
    max_iter: int,
    X0: np.ndarray | None,
) -> tuple[np.ndarray, bool]:
    """Column-batched BiCGSTAB; each column is an independent system sharing the matrix products."""
    dtype = np.result_type(B.dtype, np.float64)

    def apply(V: np.ndarray) -> np.ndarray:
        return V - gamma * (product @ V)

    X = np.zeros_like(B, dtype=dtype) if X0 is None else X0.astype(dtype).copy()
    R = B - apply(X)
    b_norm = np.linalg.norm(B, axis=0)
    b_norm[b_norm == 0] = 1.0
    active = np.flatnonzero(np.linalg.norm(R, axis=0) > tol * b_norm)
    R_hat = R.copy()
    rho = np.ones(B.shape[1], dtype)
    alpha = np.ones(B.shape[1], dtype)
    omega = np.ones(B.shape[1], dtype)
    V = np.zeros_like(X)
    P = np.zeros_like(X)
    for _ in range(max_iter):
        if active.size == 0:
            return X, True
        c = active
        r, rh = R[:, c], R_hat[:, c]
        rho_new = np.einsum("ij,ij->j", rh, r)
        beta = (rho_new / rho[c]) * (alpha[c] / omega[c])
        p = r + beta * (P[:, c] - omega[c] * V[:, c])
        v = apply(p)
        alpha_c = rho_new / np.einsum("ij,ij->j", rh, v)
        s = r - alpha_c * v
        t = apply(s)
        tt = np.einsum("ij,ij->j", t, t)
        omega_c = np.where(tt > 0, np.einsum("ij,ij->j", t, s) / np.where(tt > 0, tt, 1.0), 0.0)
        X[:, c] += alpha_c * p + omega_c * s
        R[:, c] = s - omega_c * t
        P[:, c], V[:, c] = p, v
        rho[c], alpha[c], omega[c] = rho_new, alpha_c, omega_c
        res = np.linalg.norm(R[:, c], axis=0)
        unconverged = res > tol * b_norm[c]
        if not np.all(np.isfinite(res)) or np.any(unconverged & (omega_c == 0)):
            return X, False  # breakdown or stagnation
        active = c[unconverged]
    return X, active.size == 0
