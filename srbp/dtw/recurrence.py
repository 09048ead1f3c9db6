"""The DTW dynamic-programming recurrence, written once for every DTW variant of the package.

Cumulative cost ``D(i, j) = c(i, j) + min(D(i-1, j-1), D(i-1, j), D(i, j-1))`` over the cells
of the Sakoe-Chiba band (:func:`band`), both ends anchored (``D(-1, -1) = 0``); the distance
is ``sqrt(D(T_a - 1, T_b - 1))``. The programme runs row by row over two buffers of
``T_b + 1`` float64 (index ``j + 1`` holds column ``j``, index 0 the virtual column; the row
before the first is ``inf`` but index 0, which is 0). :func:`dp_step` is the step of one cell
from its local cost; a row feeds the cells of its band with their local costs, from one of the
two cost formulations:

* :func:`frame_row`: costs from the frames themselves (:func:`frame_cost`, the squared
  Euclidean distance): the exact reference :func:`srbp.dtw.kernel.dtw_direct` and the
  early-abandoning search of :mod:`srbp.query.search` (whose rows are library frames and
  columns query frames; its LB_Kim bound uses :func:`frame_cost` too);
* :func:`gram_row`: costs from one BLAS product of centred frames, a cell at risk of
  cancellation recomputed exactly: the block kernels of :mod:`srbp.dtw.kernel`, every matrix.

A cell's cost is computed and fed to its step in the same iteration (the step's dependency
chain overlaps the next cost's arithmetic). The order of the operations of a cell is the same
in every variant (the cost, then the minimum of the diagonal, the cell above and the cell to
the left, in that order, then one addition), so the variants agree bit for bit wherever their
local costs do. The rows and the step are inlined into their numba callers
(``inline="always"``); :func:`band` is a plain call, once a row.

Numba facts that shape this module (numba 0.68, measured on the SBU matrices): inlined helpers
that write into an array argument (a row initialiser, a per-cell step storing into the row)
and an inlined :func:`band` made the block kernels 1.3 to 4 times slower, so :func:`dp_step`
takes and returns scalars, each row stores its cells itself and the callers initialise their
rows. And numba's cache keys a function on its own file: after editing this module, touch
``srbp/dtw/kernel.py`` and ``srbp/query/search.py`` (or remove their ``__pycache__``), or
their cached kernels keep the old recurrence.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def band(i: int, ta: int, tb: int, window: int) -> tuple[int, int]:
    """Inclusive column range ``[lo, hi]`` of row ``i`` (of ``ta`` rows, ``tb`` columns) under
    the Sakoe-Chiba band; ``window <= 0``: every column (see :mod:`srbp.dtw.kernel`)."""
    if window <= 0:
        return 0, tb - 1
    lo = i - max(0, ta - tb) - window + 1
    hi = i + max(0, tb - ta) + window - 1
    if lo < 0:
        lo = 0
    if hi > tb - 1:
        hi = tb - 1
    return lo, hi


@njit(cache=True, nogil=True, inline="always")
def dp_step(c: float, diag: float, up: float, left: float) -> float:
    """The step of one cell: ``c + min(diag, up, left)`` (its local cost plus the cheapest of
    the diagonal, the cell above and the cell to the left, compared in that order). Scalars
    only: inlined into every row loop, it adds no array bookkeeping to the hot loop."""
    best = diag
    if up < best:
        best = up
    if left < best:
        best = left
    return c + best


@njit(cache=True, nogil=True, inline="always")
def frame_cost(a: np.ndarray, fa: int, b: np.ndarray, fb: int) -> float:
    """``sum_k (a[fa, k] - b[fb, k])^2``: the local cost of frame ``fa`` of ``a`` and frame
    ``fb`` of ``b`` (``(F, d)`` arrays, any float dtype; summed in float64 in the order of
    ``k``)."""
    s = 0.0
    for k in range(a.shape[1]):
        diff = a[fa, k] - b[fb, k]
        s += diff * diff
    return s


@njit(cache=True, nogil=True, inline="always")
def frame_row(a: np.ndarray, fa: int, b: np.ndarray, fb: int, lo: int, hi: int,
              prev: np.ndarray, cur: np.ndarray) -> float:
    """One row of the programme from frame costs: frame ``fa`` of ``a`` against frames
    ``fb + lo .. fb + hi`` of ``b`` (:func:`frame_cost`), from the previous row ``prev`` into
    ``cur`` (``(T_b + 1,)``, see the module docstring); returns the row's minimum."""
    # the next row reads this one at indices lo .. hi + 2 only (the band moves by at most one
    # column a row): only the two cells bordering the band are reset, no clearing between rows
    cur[lo] = np.inf
    if hi + 2 < cur.shape[0]:
        cur[hi + 2] = np.inf
    row_min = np.inf
    for j in range(lo, hi + 1):
        v = dp_step(frame_cost(a, fa, b, fb + j), prev[j], prev[j + 1], cur[j])
        cur[j + 1] = v
        if v < row_min:
            row_min = v
    return row_min


@njit(cache=True, nogil=True, inline="always")
def gram_row(gram: np.ndarray, gi: int, rs_block: int, ni: float, r_norm: np.ndarray, rs: int,
             q_frames: np.ndarray, r_frames: np.ndarray, fi: int, cols: np.ndarray, lo: int,
             hi: int, kappa: float, prev: np.ndarray, cur: np.ndarray) -> tuple[float, int]:
    """One row of the programme from a block of dot products: query frame ``fi`` (block row
    ``gi``, squared norm ``ni``) against reference frames ``rs + lo .. rs + hi`` (block
    columns from ``rs_block``, squared norms ``r_norm``), from ``prev`` into ``cur``.

    The cost of a cell is ``ni + r_norm[rs + j] - 2 gram[gi, rs_block + j]``, or, at risk of
    cancellation (``<= kappa`` times the norm sum, :func:`srbp.dtw.kernel.cancellation_kappa`),
    recomputed exactly from the original frames as ``sum_k (q_frames[fi, k] - r_frames[rs + j,
    cols[k]])^2`` (``cols``: the reference's column permutation, the identity in file order).
    Returns the row's minimum and the number of cells recomputed exactly."""
    # the next row reads this one at indices lo .. hi + 2 only (the band moves by at most one
    # column a row): only the two cells bordering the band are reset, no clearing between rows
    cur[lo] = np.inf
    if hi + 2 < cur.shape[0]:
        cur[hi + 2] = np.inf
    row_min = np.inf
    n_exact = 0
    d = q_frames.shape[1]
    for j in range(lo, hi + 1):
        fj = rs + j
        s_norm = ni + r_norm[fj]
        c = s_norm - 2.0 * gram[gi, rs_block + j]
        if c <= kappa * s_norm:  # at risk of cancellation: exact, from the frames
            c = 0.0
            for k in range(d):
                diff = q_frames[fi, k] - r_frames[fj, cols[k]]
                c += diff * diff
            n_exact += 1
        v = dp_step(c, prev[j], prev[j + 1], cur[j])  # column j at index j + 1
        cur[j + 1] = v
        if v < row_min:
            row_min = v
    return row_min, n_exact
