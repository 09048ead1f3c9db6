"""Brute-force DTW references for the tests (and the search benchmark's baseline).

Every DTW computed, no bound, no abandoning: the DTW of a query, minimised over column
permutations, to every sequence of a :class:`srbp.query.search.Library`, from
:func:`srbp.dtw.kernel.dtw_direct_cost` (local costs from the frames' differences, the same
cells and sums as the search's, so its distances equal :func:`srbp.query.search.topk`'s bit
for bit).
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
from numba import njit, prange

from srbp.dtw.kernel import dtw_direct_cost
from srbp.dtw.matrix import validate_window
from srbp.query.search import Library, SearchResult, _queries


@njit(cache=True, parallel=True)
def _all_costs(qs: np.ndarray, frames: np.ndarray, offsets: np.ndarray, window: int,
               out: np.ndarray, which: np.ndarray) -> None:
    """``out[c]``: min over ``p`` of the cumulative cost of ``qs[p]`` against sequence ``c``;
    ``which[c]`` the first ``p`` reaching it."""
    for c in prange(offsets.shape[0] - 1):
        best = np.inf
        bp = -1
        for p in range(qs.shape[0]):
            v = dtw_direct_cost(frames[offsets[c]:offsets[c + 1]], qs[p], window)
            if v < best:
                best = v
                bp = p
        out[c] = best
        which[c] = bp


def all_distances(library: Library, query: np.ndarray, window: int | None = None,
                  perms: Sequence[np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """DTW of ``query`` to every library sequence, minimised over ``perms`` (default: the
    identity): ``(distances (n,) float64, matching permutation (n,) int64)``."""
    qs = _queries(query, perms, library.dim)
    out = np.empty(library.n)
    which = np.empty(library.n, dtype=np.int64)
    _all_costs(qs, library.frames, library.offsets, validate_window(window), out, which)
    return np.sqrt(out), which


def brute_force(library: Library, query: np.ndarray, k: int = 10, window: int | None = None,
                perms: Sequence[np.ndarray] | None = None) -> SearchResult:
    """Top k from :func:`all_distances` (ties: smaller index first)."""
    t0 = time.perf_counter()
    d, which = all_distances(library, query, window, perms)
    order = np.lexsort((np.arange(library.n), d))[: min(k, library.n)]
    return SearchResult(order, d[order], which[order],
                        {"seconds": time.perf_counter() - t0})
