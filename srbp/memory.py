"""Returning freed memory to the operating system between the steps of a job.

numpy's row blocks, LIBSVM's kernel cache (one float32 column of Q per allocation, freed at
the end of each binary fit) and Python objects come from the C library's heap, which keeps
freed pages for reuse: a job's resident memory then stays at its past peak plus the holes
left behind, not at what it holds. :func:`release_free_memory` hands the free pages back
(glibc's ``malloc_trim(0)``, which also releases free pages inside the heap, and Arrow's
memory pool's ``release_unused``), so the memory a job's steps leave behind does not add up.
It changes no number. Elsewhere than glibc only Arrow's pool is released.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import sys
from collections.abc import Callable


@functools.cache
def _malloc_trim() -> Callable[[int], int] | None:
    """glibc's ``malloc_trim``, or ``None`` (another C library, or none found)."""
    name = ctypes.util.find_library("c")
    if not name:
        return None
    try:
        fn = ctypes.CDLL(name).malloc_trim
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_size_t]
    fn.restype = ctypes.c_int
    return fn


def release_free_memory() -> bool:
    """Give the free pages of the heap and of Arrow's memory pool back to the operating
    system; ``True`` if the heap's could be (glibc), ``False`` where there is no
    ``malloc_trim``. A few milliseconds at most.

    Arrow's pool (mimalloc or jemalloc; the decoded batches of the Parquet files a job read)
    keeps its freed pages too: ``MemoryPool.release_unused`` returns them, when pyarrow is
    loaded.
    """
    pa = sys.modules.get("pyarrow")
    if pa is not None:
        pa.default_memory_pool().release_unused()
    fn = _malloc_trim()
    if fn is None:
        return False
    fn(0)
    return True
