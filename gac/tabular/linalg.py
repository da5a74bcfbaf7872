"""Linear solves of the discounted chain, (I - gamma M) X = B, for many right-hand sides at once.

M is row-stochastic (M 1 = 1). Small systems use a sparse LU factorisation. Large ones first try
the *extrapolated Neumann series*: X_k = sum_{j<k} Z_j with Z_j = (gamma M)^j B, plus the tail
estimate Z_k / (1 - gamma), which is exact once M^k B has mixed to a constant per column (M's
eigenvalue 1 belongs to the constant vector). Its residual is available for free,
    B - (I - gamma M)(X_k + Z_k / (1 - gamma)) = (Z_{k+1} - gamma Z_k) / (1 - gamma),
so each step costs one sparse-times-dense product and the error falls like (gamma |lambda_2|)^k,
not gamma^k as in plain score iteration. Slowly mixing chains go on to a column-batched BiCGSTAB,
and if that fails, to the LU factorisation. Large products run through torch's multi-threaded
sparse CSR kernels.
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


class SparseProduct:
    """`M @ X` for a CSR matrix and dense X, via torch's threaded CSR kernels when M is large."""

    def __init__(self, M: sp.csr_matrix) -> None:
        self.M = M.tocsr()
        self.torch_matrix = None
        if self.M.nnz >= TORCH_MIN_NNZ:
            with (
                warnings.catch_warnings()
            ):  # torch flags sparse CSR as beta; the kernels are stable
                warnings.filterwarnings("ignore", message="Sparse CSR tensor support is in beta")
                self.torch_matrix = torch.sparse_csr_tensor(
                    torch.from_numpy(self.M.indptr.astype(np.int64)),
                    torch.from_numpy(self.M.indices.astype(np.int64)),
                    torch.from_numpy(self.M.data.astype(np.float64)),
                    size=self.M.shape,
                    check_invariants=False,  # built from a valid scipy CSR matrix
                )

    def __matmul__(self, X: np.ndarray) -> np.ndarray:
        wide = X.ndim == 2 and X.shape[1] >= TORCH_MIN_COLUMNS
        if self.torch_matrix is None or X.dtype != np.float64 or not wide:
            return np.asarray(self.M @ X)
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
    product = SparseProduct(M)
    X, converged = _extrapolated_neumann(product, B2, gamma, tol)
    if not converged:
        X, converged = _bicgstab_block(product, B2, gamma, tol, max_iter, X if X0 is None else X0)
        # the recursive residual can drift from the true one: check the true residual once
        true_res = np.linalg.norm(B2 - (X - gamma * (product @ X)), axis=0)
        limit = 100 * tol * np.maximum(np.linalg.norm(B2, axis=0), 1e-300)
        if not converged or np.any(true_res > limit):
            X = _direct(M, B2, gamma)
    return X.reshape(B.shape)


def _extrapolated_neumann(
    product: SparseProduct, B: np.ndarray, gamma: float, tol: float
) -> tuple[np.ndarray, bool]:
    """Neumann series with the mixed-tail estimate Z_k / (1 - gamma); see the module docstring."""
    limit = (tol * (1.0 - gamma)) ** 2 * np.maximum(np.einsum("ij,ij->j", B, B), 1e-300)
    X = B.astype(np.float64, copy=True)  # X_1 = Z_0
    Z = B.astype(np.float64, copy=True)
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
