"""Linear solves of the discounted chain, (I - gamma M) X = B, for many right-hand sides at once.

Small systems use a sparse LU factorisation; large ones a column-batched BiCGSTAB (one sparse
matrix times a dense block per step), which converges in tens of iterations even at gamma = 0.99
because the chain's dominant eigenvalue (1, for the constant vector) is a single isolated one.
If BiCGSTAB does not reach the tolerance the solve falls back to the LU factorisation.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

DIRECT_MAX_STATES = 3000


def solve_discounted(
    M: sp.csr_matrix,
    B: np.ndarray,
    gamma: float,
    tol: float = 1e-12,
    max_iter: int = 1000,
    x0: np.ndarray | None = None,
) -> np.ndarray:
    """Solve (I - gamma M) X = B for X with the shape of B ((S,) or (S, k))."""
    vector = B.ndim == 1
    B2 = B.reshape(B.shape[0], -1)
    X0 = None if x0 is None else x0.reshape(B2.shape)
    if M.shape[0] <= DIRECT_MAX_STATES:
        X = _direct(M, B2, gamma)
    else:
        X, converged = _bicgstab_block(M, B2, gamma, tol, max_iter, X0)
        # the recursive residual can drift from the true one: check the true residual once
        true_res = np.linalg.norm(B2 - (X - gamma * (M @ X)), axis=0)
        if not converged or np.any(true_res > 100 * tol * np.maximum(np.linalg.norm(B2, axis=0), 1e-300)):
            X = _direct(M, B2, gamma)
    return X.reshape(B.shape)


def _direct(M: sp.csr_matrix, B: np.ndarray, gamma: float) -> np.ndarray:
    A = (sp.identity(M.shape[0], format="csc") - gamma * M.tocsc()).tocsc()
    lu = spla.splu(A)
    return lu.solve(np.ascontiguousarray(B, dtype=np.result_type(B.dtype, np.float64)))


def _bicgstab_block(
    M: sp.csr_matrix,
    B: np.ndarray,
    gamma: float,
    tol: float,
    max_iter: int,
    X0: np.ndarray | None,
) -> tuple[np.ndarray, bool]:
    """Column-batched BiCGSTAB; each column is an independent system sharing the matrix products."""
    dtype = np.result_type(B.dtype, M.dtype)
    Mt = M.astype(dtype)

    def apply(V: np.ndarray) -> np.ndarray:
        return V - gamma * (Mt @ V)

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
