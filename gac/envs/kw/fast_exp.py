"""The elementwise exponential of the Keane-Wolpin passes, by whichever library computes it faster
on this CPU.

numpy's float64 `exp` is vectorised with AVX-512 (SVML) but scalar-speed elsewhere: on an AVX2-only
AMD EPYC it measured 8.5-10.5 ns per element against 3.4 ns for torch's (SLEEF, same results to
~1 ulp), and the exponentials of the soft backup and the occupancy pass are a third of a KW
gradient's time. The choice is measured once per process on a small array (`exp_backend`), so a
machine where numpy is faster keeps numpy.
"""

from __future__ import annotations

import time
from functools import cache

import numpy as np
import torch

_PROBE_SIZE = 1 << 16
_PROBE_REPEATS = 5


def _timed(fn, x: np.ndarray, out: np.ndarray) -> float:
    best = float("inf")
    for _ in range(_PROBE_REPEATS):
        t0 = time.perf_counter()
        fn(x, out)
        best = min(best, time.perf_counter() - t0)
    return best


def _numpy_exp(x: np.ndarray, out: np.ndarray) -> None:
    np.exp(x, out=out)


def _torch_exp(x: np.ndarray, out: np.ndarray) -> None:
    torch.exp(torch.from_numpy(x), out=torch.from_numpy(out))


@cache
def exp_backend() -> str:
    """ "numpy" or "torch": the faster float64 exponential on this CPU (measured once)."""
    x = -np.random.default_rng(0).random(_PROBE_SIZE) * 30.0
    out = np.empty_like(x)
    torch_s = _timed(_torch_exp, x, out)
    numpy_s = _timed(_numpy_exp, x, out)
    return "torch" if torch_s < numpy_s else "numpy"


def exp_into(x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """exp(x) written into `out` (default: in place into x); x and out C-contiguous arrays of one
    float dtype and shape. Returns out."""
    out = x if out is None else out
    if out.shape != x.shape or out.dtype != x.dtype:
        raise ValueError(f"exp_into: out {out.shape} {out.dtype} for x {x.shape} {x.dtype}")
    if exp_backend() == "torch" and x.flags.c_contiguous and out.flags.c_contiguous:
        _torch_exp(x, out)
    else:
        np.exp(x, out=out)
    return out
