import copy
import pickle

import numpy as np
import pytest
import scipy.sparse as sp

from gac.tabular import TabularMDP
from tests.tabular.conftest import random_transitions


def _valid(S=4, A=2, seed=0):
    rng = np.random.default_rng(seed)
    return random_transitions(rng, S, A), np.full(S, 1.0 / S)


def test_dense_and_sparse_inputs_agree():
    P, p0 = _valid()
    dense = TabularMDP(P, p0, 0.9)
    sparse = TabularMDP(sp.csr_matrix(P.reshape(8, 4)), p0, 0.9)
    assert (
        (dense.num_states, dense.num_actions) == (sparse.num_states, sparse.num_actions) == (4, 2)
    )
    np.testing.assert_allclose(dense.P.toarray(), sparse.P.toarray())


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda P, p0: (P * 1.01, p0, 0.9, None), "rows must sum to 1"),
        (lambda P, p0: (np.where(P == P.max(), -0.1, P), p0, 0.9, None), "negative"),
        (lambda P, p0: (P, p0, 1.5, None), "gamma must be in"),
        (lambda P, p0: (P, p0, -0.1, None), "gamma must be in"),
        (lambda P, p0: (P, p0, 1.0, None), "needs gamma < 1"),
        (lambda P, p0: (P, p0[:3], 0.9, None), "states but initial has"),
        (lambda P, p0: (P[:, :, :3], p0, 0.9, None), "shape (S, A, S)"),
        (lambda P, p0: (P, p0 * 2, 0.9, None), "initial distribution must sum to 1"),
        (lambda P, p0: (P, p0, 0.9, -1), "horizon"),
        (lambda P, p0: (P, p0, 0.9, 2.5), "horizon"),
        (lambda P, p0: (np.full_like(P, np.nan), p0, 0.9, None), "NaN"),
        (lambda P, p0: (sp.csr_matrix(P.reshape(8, 4)[:7]), p0, 0.9, None), "multiple of S"),
    ],
)
def test_bad_mdps_are_refused(mutate, message):
    P, p0 = _valid()
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        TabularMDP(*mutate(P, p0))


def test_finite_horizon_allows_gamma_one():
    P, p0 = _valid()
    assert TabularMDP(P, p0, 1.0, horizon=5).finite


def test_inputs_are_not_mutated():
    """Canonicalising the sparse matrix (sorting, summing duplicates) must not touch the caller's arrays."""
    indices = np.array([3, 1, 1, 0, 2, 2, 0, 3])  # unsorted, with duplicates
    data = np.full(8, 0.5)
    indptr = np.arange(0, 9, 2)
    P = sp.csr_matrix((data, indices, indptr), shape=(4, 4))
    before = (P.indices.copy(), P.data.copy())
    TabularMDP(P, np.full(4, 0.25), 0.9)
    np.testing.assert_array_equal(P.indices, before[0])
    np.testing.assert_array_equal(P.data, before[1])


def test_next_expectation_of_many_columns_on_a_large_mdp_equals_scipys_product() -> None:
    """Above TORCH_MIN_NNZ a block of columns goes through SparseProduct (built once, kept on
    the MDP): the same numbers as scipy's P @ v; a single vector stays on scipy's route."""
    from gac.tabular.linalg import TORCH_MIN_NNZ

    rng = np.random.default_rng(0)
    S, A, k = 12_000, 2, 10
    indices = rng.integers(S, size=(S * A, k))
    probs = rng.random((S * A, k))
    probs /= probs.sum(axis=1, keepdims=True)
    P = sp.csr_matrix(
        (probs.ravel(), indices.ravel(), np.arange(0, S * A * k + 1, k)), shape=(S * A, S)
    )
    mdp = TabularMDP(P, np.full(S, 1.0 / S), 0.9)
    assert mdp.P.nnz >= TORCH_MIN_NNZ
    values = rng.normal(size=(S, 5))
    expected = (mdp.P @ values).reshape(S, A, 5)
    np.testing.assert_allclose(mdp.next_expectation(values), expected, rtol=1e-12, atol=1e-12)
    assert mdp._wide_product is not None
    for clone in (pickle.loads(pickle.dumps(mdp)), copy.deepcopy(mdp)):  # the cache is dropped
        assert clone._wide_product is None
        np.testing.assert_allclose(clone.next_expectation(values), expected, rtol=1e-12)
    vector = values[:, 0]
    np.testing.assert_allclose(mdp.next_expectation(vector), expected[..., 0], rtol=1e-12)
