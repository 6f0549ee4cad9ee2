"""Process-level performance settings.

Batched kernels allocate and free arrays of a few MiB per chunk or block. With
glibc's default policy such blocks are returned to the operating system
(heap trimming, mmap for large blocks) and faulted in again on the next
allocation, which costs about a third of the run time of the batched UT and
~10 % of the Monte Carlo. :func:`tune_allocator` keeps freed memory in the
heap instead. It changes only allocator policy, never results; every pipeline
job calls it at start-up, and notebook users may call it once.
"""

from __future__ import annotations

import ctypes
import ctypes.util

__all__ = ["tune_allocator"]

_M_TRIM_THRESHOLD = -1  # from glibc <malloc.h>
_M_MMAP_THRESHOLD = -3


def tune_allocator(trim_threshold: int = 512 * 2**20, mmap_threshold: int = 32 * 2**20) -> bool:
    """Ask glibc to keep up to ``trim_threshold`` bytes of freed heap and to serve blocks below
    ``mmap_threshold`` from the heap. Returns True if applied (False on non-glibc systems)."""
    name = ctypes.util.find_library("c")
    if not name:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    return bool(mallopt(_M_TRIM_THRESHOLD, int(trim_threshold))) and bool(mallopt(_M_MMAP_THRESHOLD, int(mmap_threshold)))
