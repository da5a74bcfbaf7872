"""The three routes of `solve_discounted` agree on (I - gamma M) X = B."""

import numpy as np
import pytest
import scipy.sparse as sp

from gac.tabular.linalg import (
    COLUMN_BLOCK,
    SparseProduct,
    _bicgstab_block,
    _direct,
    _extrapolated_neumann,
    _refined_neumann,
    constant_tail_weights,
    from_column_blocks,
    kernel_width,
    solve_discounted,
    stationary_weights,
    to_column_blocks,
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


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_blocked_torch_product_matches_scipy(dtype):
    """Above TORCH_MIN_NNZ the product runs on column blocks through torch (int32 indices):
    the same numbers as scipy's, for widths that are and are not multiples of the block."""
    M = chain(25_000, 10, 3)  # 250k nonzeros: the torch route
    product = SparseProduct(M, dtype=dtype)
    rng = np.random.default_rng(4)
    x = rng.normal(size=25_000).astype(dtype)  # a single vector: scipy's, no torch copy of M
    np.testing.assert_allclose(product @ x, M.astype(dtype) @ x, rtol=1e-12)
    assert product.uses_torch and product._torch_matrix is None
    assert product.torch_matrix is not None
    for width in (2, COLUMN_BLOCK, 2 * COLUMN_BLOCK + 1):
        X = rng.normal(size=(25_000, width)).astype(dtype)
        rtol = 1e-5 if dtype == np.float32 else 1e-12
        np.testing.assert_allclose(product @ X, M.astype(dtype) @ X, rtol=rtol, atol=rtol)


def test_mixed_precision_refinement_meets_the_float64_tolerance():
    """The float32 rounds refined on the float64 residual reach the same 1e-12 residual test as
    the float64 series and agree with the LU solve, on a chain small enough for LU (600 states)
    and on one large enough for torch's blocked products (25k states, against the float64
    series: LU's fill-in on a random chain that size takes minutes)."""
    gamma = 0.99
    for M, reference in (
        (chain(600, 6, 0), lambda M, B: _direct(M, B, gamma)),
        (
            chain(25_000, 10, 5),
            lambda M, B: _extrapolated_neumann(SparseProduct(M), B, gamma, 1e-13)[0],
        ),
    ):
        B = np.random.default_rng(6).normal(size=(M.shape[0], 6))
        X, converged, mixes = _refined_neumann(SparseProduct(M), B, gamma, 1e-12)
        assert converged and mixes
        residual = np.linalg.norm(B - (X - gamma * (M @ X)), axis=0)
        assert np.all(residual <= 1e-12 * np.linalg.norm(B, axis=0))
        exact = reference(M, B)
        np.testing.assert_allclose(X, exact, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(solve_discounted(M, B, gamma), exact, rtol=1e-9, atol=1e-9)


def test_slowly_mixing_block_goes_to_bicgstab_and_still_solves():
    """A lazy chain's float32 series does not converge within NEUMANN_MAX_ITER (at lazy 0.97,
    gamma |lambda_2| ~ 0.96): the refinement says so (mixes=False) and solve_discounted answers
    through BiCGSTAB or LU. (At lazy 0.9 the rounds, asking only 2e-5 each, still converge.)"""
    M = chain(600, 6, 0, lazy=0.97)
    B = np.random.default_rng(1).normal(size=(600, 5))
    _, converged, mixes = _refined_neumann(SparseProduct(M), B, 0.99, 1e-12)
    assert not converged and not mixes
    np.testing.assert_allclose(
        solve_discounted(M, B, 0.99), _direct(M, B, 0.99), rtol=1e-8, atol=1e-8
    )


@pytest.mark.parametrize("width", [1, COLUMN_BLOCK, 2 * COLUMN_BLOCK + 1])
def test_column_blocks_round_trip_and_multiply_as_the_columns_do(width):
    """The refinement's layout, (blocks, n, COLUMN_BLOCK) with zero padding: back to the same
    columns, and a blocked product is the product of the columns (torch's route and scipy's)."""
    rng = np.random.default_rng(7)
    X = rng.normal(size=(25_000, width))
    blocks = to_column_blocks(X)
    assert blocks.shape == (-(-width // COLUMN_BLOCK), 25_000, COLUMN_BLOCK)
    np.testing.assert_array_equal(from_column_blocks(blocks, width), X)
    for M in (chain(25_000, 10, 3), chain(300, 4, 3)):  # torch's CSR kernel / scipy's
        Y = rng.normal(size=(M.shape[0], width))
        product = SparseProduct(M)
        np.testing.assert_allclose(
            from_column_blocks(product @ to_column_blocks(Y), width), M @ Y, rtol=1e-12, atol=1e-12
        )


def test_blocked_products_slice_blocks_wider_than_the_kernel():
    """The layout is 8 columns wide; torch's kernel takes rows of 32 bytes (8 float32, 4
    float64): a float32 block goes in whole, a float64 one in two slices, both equal to scipy's
    product of the same columns."""
    assert kernel_width(np.float32) == COLUMN_BLOCK == 2 * kernel_width(np.float64)
    M = chain(25_000, 10, 3)
    Y = np.random.default_rng(8).normal(size=(25_000, 2 * COLUMN_BLOCK + 3))
    for dtype, rtol in ((np.float32, 1e-5), (np.float64, 1e-12)):
        product = SparseProduct(M, dtype=dtype)
        assert product.width == kernel_width(dtype)
        blocked = product @ to_column_blocks(Y.astype(dtype))
        assert blocked.dtype == dtype
        np.testing.assert_allclose(
            from_column_blocks(blocked, Y.shape[1]),
            M.astype(dtype) @ Y.astype(dtype),
            rtol=rtol,
            atol=rtol,
        )


def test_stationary_weights_are_the_chains_stationary_distribution():
    M = chain(600, 6, 0)
    mu = stationary_weights(M, tol=1e-12, max_iter=500)
    assert mu.sum() == pytest.approx(1.0) and mu.min() > 0
    np.testing.assert_allclose(mu @ M, mu, atol=1e-12)


def test_series_tail_is_exact_with_any_weights_summing_to_one():
    """The constant tail's residual Z_k - (w . Z_k) 1 is exact for any weights w with sum 1:
    uniform weights instead of the stationary ones still reach the LU answer (the stationary
    ones make the error about the residual)."""
    M = chain(600, 6, 0)
    B = np.random.default_rng(1).normal(size=(600, 5))
    exact = _direct(M, B, 0.99)
    for weights in (np.full(600, 1 / 600), stationary_weights(M)):
        X, ok = _extrapolated_neumann(SparseProduct(M), B, 0.99, 1e-12, weights=weights)
        assert ok
        np.testing.assert_allclose(X, exact, rtol=1e-8, atol=1e-8)


def test_the_constant_tail_only_for_row_stochastic_chains():
    """An occupancy solves with M^T (columns sum to one): no constant tail there, and
    solve_discounted still answers through the general one."""
    M = chain(600, 6, 0)
    assert constant_tail_weights(M) is not None
    assert constant_tail_weights(M.T.tocsr()) is None
    B = np.random.default_rng(2).normal(size=(600, 3))
    np.testing.assert_allclose(
        solve_discounted(M.T.tocsr(), B, 0.99), _direct(M.T.tocsr(), B, 0.99), rtol=1e-8, atol=1e-8
    )


def test_a_warm_start_meets_the_cold_solves_residual_test():
    """x0 starts the series from its residual: a perturbed guess and a far one come back with
    residual <= tol ||B|| and the LU answer; a guess that already meets the test comes back as it
    is (soft VI's last Newton steps)."""
    M = chain(600, 6, 0)
    b = np.random.default_rng(3).normal(size=600)
    exact = _direct(M, b[:, None], 0.99)[:, 0]
    rng = np.random.default_rng(4)
    for x0 in (exact + 1e-6 * rng.normal(size=600), np.zeros(600)):
        x = solve_discounted(M, b, 0.99, x0=x0)
        residual = np.linalg.norm(b - (x - 0.99 * (M @ x)))
        assert residual <= 1e-12 * np.linalg.norm(b)
        np.testing.assert_allclose(x, exact, rtol=1e-8, atol=1e-8)
    cold = solve_discounted(M, b, 0.99)
    np.testing.assert_array_equal(solve_discounted(M, b, 0.99, x0=cold), cold)
