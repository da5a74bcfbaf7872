"""bench/bench_algos.py's floor on GAC / SAC: the Eq. 4 output layer's unavoidable matmuls, timed
alone, added to SAC's step."""

from __future__ import annotations

import pytest

from bench.bench_algos import BATCH, gac_floor_lines, head_floor


def test_the_head_floor_times_the_four_matmuls_of_the_output_layer() -> None:
    calls = []

    def one_second(fn) -> float:
        calls.append(fn().shape)
        return 1.0

    floor = head_floor(dim_theta=10, width=4, best_of=one_second)
    # online and target forward (counted twice), the weight gradient and the input gradient
    assert calls == [(BATCH, 10), (4, 10), (BATCH, 4)]
    assert floor["eq4_head_floor_4_ms"] == pytest.approx(4000.0)
    assert floor["matmul_gflops"] == pytest.approx(4 * 2 * BATCH * 4 * 10 / 4.0 / 1e9)


def test_the_floor_line_adds_the_head_to_sacs_step() -> None:
    spots = [{"task": "walker_walk", "eq4_head_floor_256_ms": 6.0}]
    (line,) = gac_floor_lines({"sac": 0.012}, spots)
    assert "**1.50x SAC**" in line
    assert gac_floor_lines({"sac": 0.012}, [{"task": "walker_walk"}]) == []
