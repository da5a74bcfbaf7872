"""The tabular bench's product floor (bench/bench_tabular.py): the products the solvers make are
counted by kind, the counter leaves SparseProduct as it was, and the floor is their time over
soft VI's."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import torch

from bench.bench_tabular import counted_products, measure_one, product_floor
from gac.tabular.linalg import SparseProduct, to_column_blocks


def test_products_are_counted_by_kind_and_the_counter_restores_the_product() -> None:
    original = SparseProduct.__matmul__
    M = SparseProduct(sp.csr_matrix(np.eye(3)[[1, 2, 0]]))
    with counted_products() as counts:
        M @ np.ones(3)
        M @ np.ones((3, 5))
        M @ to_column_blocks(np.ones((3, 16)))
        M @ to_column_blocks(np.ones((3, 16)))
    assert counts == {"float64 x1": 1, "float64 x5": 1, "float64 x16": 2}
    assert SparseProduct.__matmul__ is original
    M @ np.ones(3)
    assert sum(counts.values()) == 4  # nothing counted after the block


def test_the_floor_is_the_solves_products_time_over_soft_vis_time() -> None:
    products = {"product_seconds": {"float64 x1": 0.01, "float32 x64": 0.1, "float64 x64": 0.2}}
    solve = {"products": {"float32 x64": 20, "float64 x64": 4}}
    assert product_floor(solve, {"seconds": 1.4}, products) == pytest.approx(2.8 / 1.4)
    assert product_floor({"products": {"float32 x8": 1}}, {"seconds": 1.0}, products) is None


def test_the_solve_on_the_bench_problem_makes_blocks_of_all_d_columns() -> None:
    """At 1e4 state-actions (scipy's products) the Q-gradient solve's products are 64-column
    blocks and soft VI's single vectors, as the floor table reads them."""
    threads = torch.get_num_threads()
    try:
        solve = measure_one(10_000, "solve", full=False, threads=threads)
        vi = measure_one(10_000, "soft_vi", full=False, threads=threads)
    finally:
        torch.set_num_threads(threads)
    assert set(solve["products"]) <= {"float64 x64", "float32 x64"} and solve["products"]
    assert set(vi["products"]) == {"float64 x1"} and vi["products"]["float64 x1"] > 5
