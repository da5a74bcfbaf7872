"""Linear solves of the discounted chain, (I - gamma M) X = B, for many right-hand sides at once.

M is a chain's transition matrix (row-stochastic, M 1 = 1) or its transpose (an occupancy's).
Small systems use a sparse LU factorisation. Large ones first try the *extrapolated Neumann
series*: X_k = sum_{j<k} Z_j with Z_j = (gamma M)^j B, for which (I - gamma M) X_k = B - Z_k,
plus a tail estimate that is exact once M^k B has settled on the eigenvector of eigenvalue 1.
Each step costs one sparse-times-dense product, the residual comes for free, and the error falls
like (gamma |lambda_2|)^k, not gamma^k as in plain score iteration. Two tails:
- the *constant tail* (M row-stochastic, blocks of columns): X_k + a_k 1 / (1 - gamma), residual
      B - (I - gamma M)(X_k + a_k 1 / (1 - gamma)) = Z_k - a_k 1
  exact for any level; with a_k = mu . Z_k and weights mu summing to one it falls with the
  unmixed part of Z_k. mu estimates M's stationary distribution (`stationary_weights`, a few
  single-vector products), so the residual has almost no component along the slow direction
  and the error is about the residual;
- the *general tail* (single vectors, as soft VI's Newton steps; any M, as an occupancy's M^T):
  X_k + gamma Z_{k-1} / (1 - gamma), residual (Z_k - gamma Z_{k-1}) / (1 - gamma), which carries
  the unmixed part divided by 1 - gamma: at the same k about 1 / (1 - gamma) times the constant
  tail's, three more products a round on the tabular bench's chain (gamma |lambda_2| ~ 0.23).
Slowly mixing chains go on to a column-batched BiCGSTAB, and if that fails, to the LU
factorisation.

Blocks of right-hand sides (the d columns of a Q-gradient) are where the time goes: on a large
chain every nonzero of M fetches a random row of X, so a product is bound by memory latency, not
by arithmetic. Three things make it cheaper, measured on the tabular bench's chain (1e7
nonzeros, 64 columns, one thread, a training job on the other core): the product runs on
*column blocks* through torch's CSR kernel with int32 indices, which is fastest on rows of 32
bytes of X (`kernel_width`: 64 float32 columns in slices of 8 take 0.14 s, of 4 0.24 s, of 32
0.45 s; 64 float64 columns in slices of 4 0.35 s, of 8 0.77 s), the blocks of `COLUMN_BLOCK`
columns laid out contiguously for the whole series (`to_column_blocks`: no strided copy in or
out of a float32 product); the constant tail; and on such a chain the series runs in *mixed
precision*, a classical iterative refinement: the float32 series solves (I - gamma M) D = R for the float64 residual R, X += D in
float64, and R = B - (I - gamma M) X is recomputed in float64, until every column meets the same
float64 residual test as the float64 route (which it falls back to). Each round gains what
float32 allows (M rounded to float32 leaves a residual of about 1e-6 of B), so three rounds
reach 1e-12.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import torch

DIRECT_MAX_STATES = 400  # LU fill-in on random graphs grows fast; Krylov wins above this
TORCH_MIN_NNZ = 200_000
TORCH_MIN_COLUMNS = 2  # for single vectors scipy's matvec is as fast as torch's CSR kernel
COLUMN_BLOCK = 8  # columns per block of the blocked layout (`to_column_blocks`)
KERNEL_ROW_BYTES = (
    32  # torch's CSR kernel is fastest on rows of 32 bytes of X: 8 float32, 4 float64
)
NEUMANN_MAX_ITER = 200
REFINE_MIN_COLUMNS = 2  # mixed precision for blocks of a large M (torch's products); else float64
REFINE_INNER_TOL = 2e-5  # a float32 round's deepest residual target; its rounding floor: ~3e-6
REFINE_MAX_ROUNDS = 6


def kernel_width(dtype: type) -> int:
    """Columns of X per call of torch's CSR kernel for this dtype (`KERNEL_ROW_BYTES` a row)."""
    return max(1, KERNEL_ROW_BYTES // np.dtype(dtype).itemsize)


class SparseProduct:
    """`M @ X` for a CSR matrix and dense X in float64 (or float32: `dtype=np.float32`). A large M
    times a block of columns runs through torch's CSR kernel, `kernel_width(dtype)` columns at a
    time (8 in float32, 4 in float64); that kernel's copy of M (index-sorted, int32) is built on
    the first such product, so a product that only ever meets single vectors (soft VI's Newton
    steps) never pays for it."""

    def __init__(self, M: sp.csr_matrix, dtype: type = np.float64) -> None:
        self.dtype = np.dtype(dtype)
        self.M = M.tocsr().astype(self.dtype, copy=False)
        self.uses_torch = self.M.nnz >= TORCH_MIN_NNZ  # for blocks of columns
        self.width = kernel_width(self.dtype)
        self._torch_matrix = None

    @property
    def torch_matrix(self) -> torch.Tensor | None:
        """torch's CSR copy of M (None below `TORCH_MIN_NNZ` nonzeros), built on first use."""
        if not self.uses_torch or self._torch_matrix is not None:
            return self._torch_matrix
        self.sort_indices()  # rows of X fetched in order: fewer cache misses
        index = np.int32 if self.M.nnz < np.iinfo(np.int32).max else np.int64
        with warnings.catch_warnings():  # torch flags sparse CSR as beta; the kernels are stable
            warnings.filterwarnings("ignore", message="Sparse CSR tensor support is in beta")
            self._torch_matrix = torch.sparse_csr_tensor(
                torch.from_numpy(self.M.indptr.astype(index)),
                torch.from_numpy(self.M.indices.astype(index)),
                torch.from_numpy(np.ascontiguousarray(self.M.data)),
                size=self.M.shape,
                check_invariants=False,  # built from a valid scipy CSR matrix
            )
        return self._torch_matrix

    def sort_indices(self) -> sp.csr_matrix:
        """M with its column indices sorted within each row (a sorted copy, once); returns it."""
        if not self.M.has_sorted_indices:
            self.M = self.M.sorted_indices()
        return self.M

    def __matmul__(self, X: np.ndarray) -> np.ndarray:
        if X.ndim == 3:
            return self._blocked(X)
        wide = X.ndim == 2 and X.shape[1] >= TORCH_MIN_COLUMNS
        if not self.uses_torch or X.dtype != self.dtype or not wide:
            return np.asarray(self.M @ X)
        out = np.empty((self.M.shape[0], X.shape[1]), dtype=self.dtype)
        for j in range(0, X.shape[1], self.width):
            block = torch.from_numpy(np.ascontiguousarray(X[:, j : j + self.width]))
            out[:, j : j + self.width] = (self.torch_matrix @ block).numpy()
        return out

    def _blocked(self, X: np.ndarray) -> np.ndarray:
        """`M @ X[b]` for each block of a column-blocked X, (blocks, n, width) (`to_column_blocks`).
        A block as wide as the kernel's rows goes in and comes out as it is; a wider one (a
        float64 product of the float32 layout) is copied in slices of the kernel's width, which
        costs far less than the kernel on rows wider than it likes (bench: 0.35 s against 0.77 s
        for 64 float64 columns in slices of 4 or blocks of 8)."""
        out = np.empty((X.shape[0], self.M.shape[0], X.shape[2]), dtype=self.dtype)
        if not self.uses_torch or X.dtype != self.dtype:
            for b in range(X.shape[0]):
                out[b] = self.M @ X[b]
            return out
        target = torch.from_numpy(out)
        for b in range(X.shape[0]):
            if X.shape[2] <= self.width:
                block = torch.from_numpy(np.ascontiguousarray(X[b]))
                torch.mm(self.torch_matrix, block, out=target[b])
                continue
            for j in range(0, X.shape[2], self.width):
                part = torch.from_numpy(np.ascontiguousarray(X[b, :, j : j + self.width]))
                target[b, :, j : j + self.width] = self.torch_matrix @ part
        return out


def to_column_blocks(X: np.ndarray, width: int = COLUMN_BLOCK) -> np.ndarray:
    """(n, d) -> (ceil(d / width), n, width), zero columns padding the last block: the layout in
    which a series of blocked products runs without a strided copy per product."""
    n, d = X.shape
    blocks = -(-d // width)
    out = np.zeros((blocks, n, width), dtype=X.dtype)
    full = d // width
    out[:full] = X[:, : full * width].reshape(n, full, width).transpose(1, 0, 2)
    if full < blocks:
        out[full, :, : d - full * width] = X[:, full * width :]
    return out


def from_column_blocks(X: np.ndarray, columns: int) -> np.ndarray:
    """The inverse of `to_column_blocks`: (blocks, n, width) -> (n, columns)."""
    blocks, n, width = X.shape
    return X.transpose(1, 0, 2).reshape(n, blocks * width)[:, :columns].copy()


def _column_squares(X: np.ndarray) -> np.ndarray:
    """Squared norm of every column of an (n, d) or column-blocked (blocks, n, width) array, flat
    in column order (a blocked array's padding columns last)."""
    if X.ndim == 3:
        return np.einsum("bic,bic->bc", X, X).reshape(-1)
    return np.einsum("ij,ij->j", X, X)


def solve_discounted(
    M: sp.csr_matrix,
    B: np.ndarray,
    gamma: float,
    tol: float = 1e-12,
    max_iter: int = 1000,
    x0: np.ndarray | None = None,
) -> np.ndarray:
    """Solve (I - gamma M) X = B for X with the shape of B ((S,) or (S, k)), to a residual of
    `tol` times ||B|| per column. `x0`, a guess (soft VI's previous value), starts the series
    from its residual R0 = B - (I - gamma M) x0: the correction then needs only a residual of
    tol ||B|| / ||R0||, so a close guess costs a few products instead of a whole solve."""
    B2 = B.reshape(B.shape[0], -1)
    X0 = None if x0 is None else x0.reshape(B2.shape)
    if M.shape[0] <= DIRECT_MAX_STATES:
        return _direct(M, B2, gamma).reshape(B.shape)
    product = SparseProduct(M)
    converged, mixes = False, True
    if B2.shape[1] >= REFINE_MIN_COLUMNS and X0 is None and product.uses_torch:
        X, converged, mixes = _refined_neumann(product, B2, gamma, tol)
    if not converged and mixes:
        wide = B2.shape[1] >= REFINE_MIN_COLUMNS  # single vectors: not worth the weights' steps
        weights = constant_tail_weights(product.M) if wide else None
        if X0 is None:
            X, converged = _extrapolated_neumann(product, B2, gamma, tol, weights=weights)
        else:
            X, converged = _warm_neumann(product, B2, gamma, tol, X0, weights)
    if not converged:
        X, converged = _bicgstab_block(product, B2, gamma, tol, max_iter, X if X0 is None else X0)
        # the recursive residual can drift from the true one: check the true residual once
        true_res = np.linalg.norm(B2 - (X - gamma * (product @ X)), axis=0)
        limit = 100 * tol * np.maximum(np.linalg.norm(B2, axis=0), 1e-300)
        if not converged or np.any(true_res > limit):
            X = _direct(M, B2, gamma)
    return X.reshape(B.shape)


def _warm_neumann(
    product: SparseProduct,
    B: np.ndarray,
    gamma: float,
    tol: float,
    X0: np.ndarray,
    weights: np.ndarray | None,
) -> tuple[np.ndarray, bool]:
    """The series from a guess: X0 + D with (I - gamma M) D = R0 = B - (I - gamma M) X0 solved
    to tol ||B_j|| / ||R0_j||, so that the answer meets the same test as a cold solve."""
    X0 = np.asarray(X0, dtype=np.float64)
    R0 = B - (X0 - gamma * (product @ X0))
    target = tol * np.maximum(np.sqrt(_column_squares(B)), 1e-300)
    left = np.sqrt(_column_squares(R0))
    if np.all(left <= target):
        return X0.copy(), True
    D, converged = _extrapolated_neumann(
        product, R0, gamma, np.minimum(target / np.maximum(left, 1e-300), 1.0), weights=weights
    )
    return X0 + D, converged


def _refined_neumann(
    product: SparseProduct, B: np.ndarray, gamma: float, tol: float
) -> tuple[np.ndarray, bool, bool]:
    """Iterative refinement (module docstring): float32 series on the float64 residual R,
    X += D, until ||R_j|| <= tol ||B_j|| for every column j. Each round asks the float32 series
    only for what is left (no less than `REFINE_INNER_TOL`, its rounding floor's margin).
    Returns (X, converged, mixes): `mixes` is False when a float32 series did not converge
    (a slowly mixing chain, for which the float64 series would not either)."""
    columns = B.shape[1]
    B = to_column_blocks(np.asarray(B, dtype=np.float64))  # every product below: block by block
    low = SparseProduct(product.sort_indices(), dtype=np.float32)  # sorted once, for both
    weights = constant_tail_weights(product.M)
    limit = tol * np.maximum(np.sqrt(_column_squares(B)), 1e-300)
    X = np.zeros_like(B)
    R = B
    for round_ in range(REFINE_MAX_ROUNDS):
        left = np.maximum(np.sqrt(_column_squares(R)), 1e-300)
        inner_tol = np.clip(0.5 * limit / left, REFINE_INNER_TOL, 0.1)
        # per-column scale: float32 keeps a tiny residual's digits
        scale = np.maximum(R.max(axis=1, keepdims=True), -R.min(axis=1, keepdims=True))
        np.maximum(scale, 1e-300, out=scale)
        scaled = np.divide(R, scale, out=np.empty(R.shape, np.float32), casting="same_kind")
        D, converged = _extrapolated_neumann(
            low,
            scaled,
            gamma,
            inner_tol,
            accumulate=np.float64,
            weights=weights,
        )
        if not converged:
            return from_column_blocks(X, columns), False, False
        D *= scale
        if round_ == 0:
            X = D  # X was zero
        else:
            X += D
        R = product @ X  # R = B - (X - gamma M X), in place of three temporaries
        R *= gamma
        R -= X
        R += B
        if np.all(np.sqrt(_column_squares(R)) <= limit):
            return from_column_blocks(X, columns), True, True
    return from_column_blocks(X, columns), False, True


def constant_tail_weights(M: sp.csr_matrix) -> np.ndarray | None:
    """The constant tail's weights (`stationary_weights`) when M is row-stochastic, else None:
    the general tail (module docstring)."""
    if np.abs(np.asarray(M.sum(axis=1)).ravel() - 1.0).max() > 1e-9:
        return None
    return stationary_weights(M)


def stationary_weights(M: sp.csr_matrix, tol: float = 1e-4, max_iter: int = 50) -> np.ndarray:
    """An estimate of the row-stochastic M's stationary distribution mu (mu M = mu, sum 1) by
    power iteration from uniform, to an L1 change of `tol` or `max_iter` steps. The series' tail
    is valid with any weights summing to one; closer to mu, its error is closer to its residual."""
    mu = np.full(M.shape[0], 1.0 / M.shape[0])
    for _ in range(max_iter):
        nxt = np.asarray(mu @ M).ravel()
        nxt /= nxt.sum()
        done = np.abs(nxt - mu).sum() <= tol
        mu = nxt
        if done:
            break
    return mu


def _weighted_column_means(weights: np.ndarray, Z: np.ndarray) -> np.ndarray:
    """weights . Z[:, j] for every column, shaped to broadcast against Z ((n, d) or blocked)."""
    if Z.ndim == 3:
        return np.einsum("i,bic->bc", weights, Z)[:, None, :]
    return (weights @ Z)[None, :]


def _extrapolated_neumann(
    product: SparseProduct,
    B: np.ndarray,
    gamma: float,
    tol: float | np.ndarray,
    accumulate: type | None = None,
    weights: np.ndarray | None = None,
) -> tuple[np.ndarray, bool]:
    """Neumann series with a tail estimate (module docstring). With `weights` (M row-stochastic;
    its stationary distribution or an estimate: `constant_tail_weights`), the constant tail
    (w . Z_k) 1 / (1 - gamma); without, the general tail gamma Z_{k-1} / (1 - gamma), exact
    for any M whose Z_k settles on an eigenvector of eigenvalue 1 (an occupancy's M^T) but with a
    residual 1 / (1 - gamma) times the unmixed part. The terms Z_j run in B's precision when it
    is float32 (else float64), the sum X in `accumulate` (default: the terms'); `tol` is one
    relative residual or one per column. B is (n, d) or column-blocked (`to_column_blocks`), and
    X comes back in B's layout."""
    dtype = np.float32 if B.dtype == np.float32 else np.float64
    limit = tol**2 * np.maximum(_column_squares(B), 1e-300)
    if weights is None:
        limit *= (1.0 - gamma) ** 2  # the test below is on (1 - gamma) times the residual
    else:
        weights = weights.astype(dtype, copy=False)
    X = B.astype(accumulate or dtype, copy=True)  # X_1 = Z_0
    Z = B.astype(dtype, copy=False)  # never written: each step makes a new Z
    residual = np.empty_like(Z)
    for _ in range(NEUMANN_MAX_ITER):
        previous, Z = Z, product @ Z
        Z *= gamma  # Z_k, with X = X_k: (I - gamma M) X_k = B - Z_k
        if weights is None:  # X_k + gamma Z_{k-1} / (1 - gamma); (1 - gamma) residual:
            np.multiply(previous, gamma, out=residual)
            np.subtract(Z, residual, out=residual)  # Z_k - gamma Z_{k-1}
        else:  # X_k + level 1 / (1 - gamma): residual Z_k - level 1
            level = _weighted_column_means(weights, Z)
            np.subtract(Z, level, out=residual)
        if np.all(_column_squares(residual) <= limit):
            if weights is None:
                previous = previous * (gamma / (1.0 - gamma))
                X += previous
            else:
                X += level * (1.0 / (1.0 - gamma))
            return X, True
        X += Z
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
