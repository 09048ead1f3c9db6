"""Exact, fast multivariate DTW distance matrices.

Public API:

* :func:`distance_matrix` / :func:`cross_distances`: in-memory matrices (BLAS block costs +
  numba DP, exact to ~5e-11 relative, see :mod:`srbp.dtw.kernel`);
* :func:`srbp.dtw.tiles.compute_matrix_dataset`: tiled Dask computation for large N, written as
  a Parquet dataset (:mod:`srbp.dtw.store`), with incremental reuse of stored distances.

``DTW_CODE_VERSION`` keys stored distances: bump it whenever the kernel's results change.
"""

from srbp.dtw.kernel import DTW_CODE_VERSION
from srbp.dtw.matrix import DTWStats, cross_distances, distance_matrix

__all__ = ["DTW_CODE_VERSION", "DTWStats", "cross_distances", "distance_matrix"]
