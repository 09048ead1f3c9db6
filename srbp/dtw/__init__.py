"""Exact, fast multivariate DTW distance matrices.

Public API:

* :func:`distance_matrix` / :func:`cross_distances`: in-memory matrices (BLAS block costs +
  numba DP, exact to ~5e-11 relative, see :mod:`srbp.dtw.kernel`);
* :func:`srbp.dtw.tiles.compute_matrix_dataset`: tiled Dask computation for large N, written as
  a Parquet dataset (:mod:`srbp.dtw.store`), with incremental reuse of stored distances.

``DTW_CODE_VERSION`` keys stored distances: bump it whenever the kernel's results change.

The names are resolved on first use, so that readers of stored matrices
(:mod:`srbp.dtw.store`, used by ``srbp evaluate`` and ``srbp report``) do not load numba.
"""

from __future__ import annotations

from srbp._lazy import lazy_exports

_LAZY = {
    "DTW_CODE_VERSION": "srbp.dtw.kernel",
    "DTWStats": "srbp.dtw.matrix",
    "cross_distances": "srbp.dtw.matrix",
    "distance_matrix": "srbp.dtw.matrix",
}

__getattr__, __all__ = lazy_exports("srbp.dtw", _LAZY)
