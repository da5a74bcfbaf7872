"""heap_allocations: nestable, restores malloc's defaults after the outermost block, even on error."""

from __future__ import annotations

import numpy as np
import pytest

from gac.envs.kw import alloc


def test_heap_allocations_nest_and_restore_after_an_error() -> None:
    with alloc.heap_allocations():
        with alloc.heap_allocations():
            big = np.ones((5, 2_000_000))  # 80 MB: an mmap without the block
            assert alloc._depth == 2
        assert alloc._depth == 1 and big.sum() == 10_000_000
    assert alloc._depth == 0
    with pytest.raises(RuntimeError), alloc.heap_allocations():
        raise RuntimeError("inside")
    assert alloc._depth == 0
