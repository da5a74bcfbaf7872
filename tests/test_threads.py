"""`num_threads` pins torch and the OpenBLAS under numpy/scipy (gac.run.threads)."""

import sys

import pytest
import torch

from gac.run.threads import blas_threads, loaded_openblas_libraries, set_num_threads


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="finds libraries in /proc")
def test_set_num_threads_pins_torch_and_every_loaded_openblas():
    before_torch, before_blas = torch.get_num_threads(), blas_threads()
    try:
        set_num_threads(1)
        assert torch.get_num_threads() == 1
        assert loaded_openblas_libraries()  # numpy's and scipy's wheels ship OpenBLAS
        assert blas_threads() and all(n == 1 for n in blas_threads())
    finally:
        torch.set_num_threads(before_torch)
        if before_blas:
            set_num_threads(max(before_blas))
            torch.set_num_threads(before_torch)


def test_zero_threads_is_refused():
    with pytest.raises(ValueError, match="num_threads must be >= 1"):
        set_num_threads(0)
