"""The three routes of `solve_discounted` agree on (I - gamma M) X = B."""

import numpy as np
import pytest
import scipy.sparse as sp

from gac.tabular.linalg import (
    SparseProduct,
    _bicgstab_block,
    _direct,
    _extrapolated_neumann,
    solve_discounted,
)


def chain(S: int, k: int, seed: int, lazy: float = 0.0) -> sp.csr_matrix:
    """A random row-stochastic chain with k successors per state (lazy > 0 mixes slowly)."""
    rng = np.random.default_rng(seed)
    rows = np.repeat(np.arange(S), k)
    M = sp.csr_matrix((rng.random(S * k), (rows, rng.integers(S, size=S * k))), shape=(S, S))
    M = sp.diags(1.0 / np.asarray(M.sum(1)).ravel()) @ M
    return (lazy * sp.identity(S) + (1 - lazy) * M).tocsr()


@pytest.mark.parametrize("lazy", [0.0, 0.9])
def test_iterative_routes_match_the_lu_solve(lazy):
    M = chain(600, 6, 0, lazy)
    B = np.random.default_rng(1).normal(size=(600, 5))
    gamma = 0.99
    exact = _direct(M, B, gamma)
    X, ok = _bicgstab_block(SparseProduct(M), B, gamma, 1e-12, 1000, None)
    assert ok
    np.testing.assert_allclose(X, exact, rtol=1e-8, atol=1e-8)
    # the fast-mixing chain converges in the Neumann stage (compared in the test below); the
    # lazy one does not within NEUMANN_MAX_ITER, so solve_discounted hands over to BiCGSTAB
    _, ok = _extrapolated_neumann(SparseProduct(M), B, gamma, 1e-12)
    assert ok == (lazy == 0.0)
    np.testing.assert_allclose(solve_discounted(M, B, gamma), exact, rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize(("lazy", "gamma"), [(0.0, 0.99), (0.0, 0.5), (0.9, 0.5), (0.9, 0.9)])
def test_extrapolated_neumann_matches_the_lu_solve(lazy, gamma):
    """Converges whenever (gamma |lambda_2|)^k is small within NEUMANN_MAX_ITER steps: a
    fast-mixing chain at any gamma, a slowly mixing one at moderate gamma (0.5^200 ~ 1e-60)."""
    M = chain(600, 6, 0, lazy)
    B = np.random.default_rng(1).normal(size=(600, 5))
    exact = _direct(M, B, gamma)
    X, ok = _extrapolated_neumann(SparseProduct(M), B, gamma, 1e-12)
    assert ok
    np.testing.assert_allclose(X, exact, rtol=1e-8, atol=1e-8)
    # and its residual meets the requested tolerance
    residual = np.linalg.norm(B - (X - gamma * (M @ X)), axis=0)
    assert np.all(residual <= 1e-9 * np.linalg.norm(B, axis=0))


def test_vector_right_hand_side_keeps_its_shape():
    M = chain(50, 3, 2)
    b = np.ones(50)
    x = solve_discounted(M, b, 0.9)
    assert x.shape == (50,)
    np.testing.assert_allclose(x, 10.0)  # (I - gamma M)^{-1} 1 = 1 / (1 - gamma)
