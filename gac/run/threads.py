"""Thread counts of the numeric libraries a run uses: torch's and the OpenBLAS under numpy/scipy.

`num_threads` pins both. Pinning torch alone is not enough: numpy's and scipy's OpenBLAS start one
thread per core, and on a machine whose cores other jobs already use those threads spin against
each other. Measured on a 2-core AVX2 EPYC with two training jobs running: one Keane-Wolpin
likelihood gradient at T = 35 (13.3M states, a few (4, S) x (S, 22) products per period) took
172 s with OpenBLAS's default threads and 3.7 s with one.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import torch

# setters exported by the OpenBLAS builds numpy and scipy ship (64-bit-integer and plain ones)
_SETTERS = (
    "scipy_openblas_set_num_threads64_",
    "scipy_openblas_set_num_threads",
    "openblas_set_num_threads64_",
    "openblas_set_num_threads",
)


def loaded_openblas_libraries() -> list[Path]:
    """The OpenBLAS shared libraries mapped into this process (Linux; [] where /proc is absent)."""
    maps = Path("/proc/self/maps")
    if not maps.exists():
        return []
    paths = set()
    for line in maps.read_text().splitlines():
        fields = line.split()
        if len(fields) >= 6 and "openblas" in Path(fields[-1]).name.lower():
            paths.add(Path(fields[-1]))
    return sorted(paths)


def _openblas_functions(names: tuple[str, ...]) -> list:
    """For every loaded OpenBLAS, the first of `names` it exports (as a ctypes function)."""
    import numpy  # noqa: F401  (numpy's OpenBLAS is then loaded)
    import scipy.linalg  # noqa: F401  (and scipy's)

    found = []
    for path in loaded_openblas_libraries():
        try:
            lib = ctypes.CDLL(str(path))  # already mapped: the same library, not a new copy
        except OSError:
            continue
        name = next((n for n in names if hasattr(lib, n)), None)
        if name is not None:
            found.append(getattr(lib, name))
    return found


def set_blas_threads(num_threads: int) -> int:
    """Set every loaded OpenBLAS's thread count; returns how many libraries were set."""
    setters = _openblas_functions(_SETTERS)
    for setter in setters:
        setter(int(num_threads))
    return len(setters)


def blas_threads() -> list[int]:
    """The thread count of every loaded OpenBLAS that reports one."""
    getters = _openblas_functions(tuple(n.replace("_set_", "_get_") for n in _SETTERS))
    return [int(getter()) for getter in getters]


def set_num_threads(num_threads: int) -> None:
    """Pin torch's intra-op threads and the BLAS threads under numpy and scipy to `num_threads`."""
    if num_threads < 1:
        raise ValueError(f"num_threads must be >= 1, got {num_threads}")
    torch.set_num_threads(int(num_threads))
    set_blas_threads(num_threads)
