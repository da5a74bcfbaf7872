"""Large temporaries without page faults: glibc's malloc serves every allocation above 32 MB
(`DEFAULT_MMAP_THRESHOLD_MAX`) by a fresh mmap, so each (A, S_k) temporary of the full model's late
periods (S_k up to 1.2M states) is faulted in page by page and returned on free: at T = 50 that
was ~40% of the solve's CPU time. `heap_allocations()` keeps such arrays on the heap for the
duration of a pass (no mmap, no trimming), so freed temporaries are reused by the next period's,
then gives the memory back (`malloc_trim`). A no-op where glibc's `mallopt` is not available.
Leaving the block restores glibc's default limits; as with any explicit `mallopt`, glibc's
dynamic mmap threshold then stays at its current value for the rest of the process.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from collections.abc import Iterator
from contextlib import contextmanager

_M_TRIM_THRESHOLD, _M_MMAP_MAX = -1, -4
_DEFAULT_MMAP_MAX = 65536
_DEFAULT_TRIM_THRESHOLD = 128 * 1024


def _libc() -> ctypes.CDLL | None:
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.mallopt, libc.malloc_trim  # noqa: B018 - glibc only
    except (OSError, AttributeError):
        return None
    return libc


_LIBC = _libc()
_depth = 0


@contextmanager
def heap_allocations() -> Iterator[None]:
    """Within the block, large allocations come from the heap and freed memory stays there;
    on leaving the outermost block the defaults are restored and free memory is trimmed."""
    global _depth
    if _LIBC is None:
        yield
        return
    if _depth == 0:
        _LIBC.mallopt(_M_MMAP_MAX, 0)
        _LIBC.mallopt(_M_TRIM_THRESHOLD, 2**31 - 1)
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if _depth == 0:
            _LIBC.mallopt(_M_MMAP_MAX, _DEFAULT_MMAP_MAX)
            _LIBC.mallopt(_M_TRIM_THRESHOLD, _DEFAULT_TRIM_THRESHOLD)
            _LIBC.malloc_trim(0)
