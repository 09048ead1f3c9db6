"""Numba dynamic-programming kernels for multivariate DTW.

Local cost between frame ``a_i`` and ``b_j`` (both ``d``-vectors, float64) is the squared
Euclidean distance ``c_ij = ||a_i - b_j||^2``; steps ``(i-1, j)``, ``(i, j-1)``, ``(i-1, j-1)``;
both ends anchored; the distance is ``sqrt(min cumulative cost)`` (the convention of
``dtaidistance.dtw_ndim.distance`` and ``tslearn.metrics.dtw``).

Fast path and exactness
-----------------------
The costs of a block of frame pairs come from one BLAS product of *centred* frames
(``a' = a - mu``, ``b' = b - mu``): ``c~_ij = n_i + m_j - 2 <a'_i, b'_j>`` with
``n_i = ||a'_i||^2`` and ``m_j = ||b'_j||^2``.  Rounding error analysis (unit roundoff ``u``,
``gamma_d = d u / (1 - d u)``) bounds ``|c~_ij - c_ij| <= (2 gamma_d + 2 u) (n_i + m_j) + u c_ij``.
A cell is accepted only when ``c~_ij > kappa (n_i + m_j)`` with
``kappa = 1.01 (2 gamma_d + 2 u) / CELL_RTOL``, which bounds its relative error by about
``CELL_RTOL``; every other cell (cancellation risk: near-identical frames) is
recomputed exactly from the *original* frames as ``sum_k (a_ik - b_jk)^2``.  All costs being
non-negative, a relative error ``<= e`` on every cell gives a relative error ``<= e`` on every path
sum and hence on the minimum, i.e. ``<= e / 2`` on the square-rooted distance.  With
``CELL_RTOL = 1e-10`` the final distance is within ~5e-11 relative of the exact-arithmetic one.

Window convention
-----------------
``window`` (int >= 1, or 0 for "no band") is dtaidistance's ``window``: with ``T_a`` rows and
``T_b`` columns, cell ``(i, j)`` (0-based) is allowed iff
``-(window - 1) - max(0, T_a - T_b) <= j - i <= (window - 1) + max(0, T_b - T_a)``.
This equals tslearn's ``sakoe_chiba_radius = window - 1`` (the band widens by the length
difference on the side of the longer sequence, so the end cell is always reachable).
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Version of the DTW definition and kernel: stored distances are reused only under the same
#: value.  Bump it whenever the results of the kernel may change.
#: 2: every tile of a matrix centres its Gram product on the matrix's frame mean (was the
#: tile's), so that distances do not depend on the tile layout (rounding-level change).
#: 3: people unordered: the grid-group blocks and whole-matrix centre of file order (was
#: blocks of up to 4,096 frames, computed whole across the diagonal, and the tile's mean);
#: a few ulps.
DTW_CODE_VERSION = "srbp-dtw-3"

#: Target bound on the relative error of one accepted BLAS-derived local cost.
CELL_RTOL = 1e-10


def cancellation_kappa(d: int) -> float:
    """Acceptance threshold ``kappa`` for BLAS-derived costs of ``d``-dimensional frames.

    A cell whose computed cost is ``<= kappa * (n_i + m_j)`` is recomputed exactly.
    """
    u = np.finfo(np.float64).eps / 2.0
    gamma = d * u / (1.0 - d * u)
    return float((2.0 * gamma + 2.0 * u) * 1.01 / CELL_RTOL)


@njit(cache=True, nogil=True)
def _band(i: int, ta: int, tb: int, window: int) -> tuple[int, int]:
    """Inclusive column range ``[lo, hi]`` of row ``i`` under the Sakoe-Chiba band."""
    if window <= 0:
        return 0, tb - 1
    lo = i - max(0, ta - tb) - window + 1
    hi = i + max(0, tb - ta) + window - 1
    if lo < 0:
        lo = 0
    if hi > tb - 1:
        hi = tb - 1
    return lo, hi


@njit(cache=True, nogil=True)
def dtw_direct(a: np.ndarray, b: np.ndarray, window: int) -> float:
    """Exact DTW distance between ``a`` (T_a, d) and ``b`` (T_b, d), costs from differences.

    Reference implementation (no BLAS); ``window <= 0`` means no band.  Returns the distance
    (square root of the minimal cumulative squared-Euclidean cost), in feature units.
    """
    ta = a.shape[0]
    tb = b.shape[0]
    d = a.shape[1]
    inf = np.inf
    prev = np.full(tb + 1, inf)
    cur = np.full(tb + 1, inf)
    prev[0] = 0.0  # virtual cell (-1, -1)
    for i in range(ta):
        lo, hi = _band(i, ta, tb, window)
        cur[:] = inf
        for j in range(lo, hi + 1):
            s = 0.0
            for k in range(d):
                diff = a[i, k] - b[j, k]
                s += diff * diff
            best = prev[j]  # diagonal (i-1, j-1), shifted by one column
            if prev[j + 1] < best:
                best = prev[j + 1]
            if cur[j] < best:
                best = cur[j]
            cur[j + 1] = s + best
        prev, cur = cur, prev
        prev[0] = inf
    return np.sqrt(prev[tb])


@njit(cache=True, nogil=True, inline="always")
def _dp_row(
    gram: np.ndarray,
    gi: int,
    rs_block: int,
    ni: float,
    r_norm: np.ndarray,
    rs: int,
    q_frames: np.ndarray,
    r_frames: np.ndarray,
    fi: int,
    cols: np.ndarray,
    lo: int,
    hi: int,
    kappa: float,
    prev: np.ndarray,
    cur: np.ndarray,
) -> tuple[float, int]:
    """One row of the dynamic programme: cells ``lo .. hi`` of row ``i`` into ``cur``.

    ``gram[gi, rs_block + j]`` is ``<a'_i, b'_j>`` (``rs_block``: the reference sequence's
    first frame in block columns), ``ni + r_norm[rs + j]`` the cell's squared-norm sum; a cell
    at risk of cancellation (see the module docstring) is recomputed exactly from the original
    frames as ``sum_k (q_frames[fi, k] - r_frames[rs + j, cols[k]])^2`` (``cols``: the
    reference's column permutation, the identity in file order). ``prev[j]`` / ``cur[j]`` hold
    column ``j - 1`` of the previous / this row (index 0: the virtual column). Returns the
    row's minimum cumulative cost and the number of cells recomputed exactly.
    """
    d = q_frames.shape[1]
    n_exact = 0
    row_min = np.inf
    # the next row reads this one at columns lo .. hi + 2 only (the band moves by at most
    # one column per row): only the two cells bordering the band need resetting
    cur[lo] = np.inf
    if hi + 2 < cur.shape[0]:
        cur[hi + 2] = np.inf
    for j in range(lo, hi + 1):
        fj = rs + j
        s_norm = ni + r_norm[fj]
        c = s_norm - 2.0 * gram[gi, rs_block + j]
        if c <= kappa * s_norm:
            c = 0.0
            for k in range(d):
                diff = q_frames[fi, k] - r_frames[fj, cols[k]]
                c += diff * diff
            n_exact += 1
        best = prev[j]  # diagonal (i-1, j-1), shifted by one column
        if prev[j + 1] < best:
            best = prev[j + 1]
        if cur[j] < best:
            best = cur[j]
        v = c + best
        cur[j + 1] = v
        if v < row_min:
            row_min = v
    return row_min, n_exact


@njit(cache=True, nogil=True)
def _dp_buffers(r_off: np.ndarray, pair_r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two rows of the dynamic programme, long enough for the longest reference of the pairs
    (``(T_max + 1,)`` float64 each, uninitialised)."""
    maxlen = 0
    for p in range(pair_r.shape[0]):
        t = r_off[pair_r[p] + 1] - r_off[pair_r[p]]
        if t > maxlen:
            maxlen = t
    return np.empty(maxlen + 1), np.empty(maxlen + 1)


@njit(cache=True, nogil=True, inline="always")
def _pair_span(q_off: np.ndarray, r_off: np.ndarray, iq: int, ir: int) -> tuple[int, int, int, int]:
    """``(first frame, frames)`` of query sequence ``iq`` and of reference sequence ``ir``."""
    qs = q_off[iq]
    rs = r_off[ir]
    return qs, q_off[iq + 1] - qs, rs, r_off[ir + 1] - rs


@njit(cache=True, nogil=True)
def dtw_pairs_block(
    gram: np.ndarray,
    qf0: int,
    rf0: int,
    q_norm: np.ndarray,
    r_norm: np.ndarray,
    q_frames: np.ndarray,
    r_frames: np.ndarray,
    q_off: np.ndarray,
    r_off: np.ndarray,
    pair_q: np.ndarray,
    pair_r: np.ndarray,
    window: int,
    kappa: float,
    out: np.ndarray,
) -> tuple[int, int, int]:
    """DTW distances of a list of (query, reference) pairs from one block of dot products.

    Parameters
    ----------
    gram : (Fq_block, Fr_block) float64
        ``<a'_f, b'_g>`` of centred frames; row ``f - qf0`` is query frame ``f``, column
        ``g - rf0`` is reference frame ``g`` (global frame numbers).
    q_norm, r_norm : (Fq,), (Fr,) float64
        Squared norms of the centred frames (global frame numbering).
    q_frames, r_frames : (Fq, d), (Fr, d) float64
        The original (uncentred) frames, used for exact recomputation.
    q_off, r_off : (nq + 1,), (nr + 1,) int64
        Frame offsets: sequence ``s`` is frames ``off[s]:off[s + 1]``.
    pair_q, pair_r : (P,) int64
        Sequence indices of the pairs to compute; their frames must lie inside the block.
    window : int
        dtaidistance-style window, ``<= 0`` for none.
    kappa : float
        Cancellation threshold from :func:`cancellation_kappa`.
    out : (P,) float64
        Receives the distances.

    Returns
    -------
    (evaluations, cells, exact_cells) : DTW evaluations run, local costs used, and how many
    of those were recomputed exactly.
    """
    identity = np.arange(q_frames.shape[1])
    n_exact = 0
    n_cells = 0
    prev, cur = _dp_buffers(r_off, pair_r)
    for p in range(pair_q.shape[0]):
        qs, ta, rs, tb = _pair_span(q_off, r_off, pair_q[p], pair_r[p])
        prev[: tb + 1] = np.inf
        prev[0] = 0.0
        for i in range(ta):
            lo, hi = _band(i, ta, tb, window)
            _, e = _dp_row(gram, qs + i - qf0, rs - rf0, q_norm[qs + i], r_norm, rs, q_frames,
                           r_frames, qs + i, identity, lo, hi, kappa, prev, cur[: tb + 1])
            n_exact += e
            n_cells += hi - lo + 1
            prev, cur = cur, prev
        out[p] = np.sqrt(prev[tb])
    return pair_q.shape[0], n_cells, n_exact


@njit(cache=True, nogil=True)
def dtw_pairs_block_perm(
    grams: np.ndarray,
    qf0: int,
    rf0: int,
    q_norm: np.ndarray,
    r_norm: np.ndarray,
    q_frames: np.ndarray,
    r_frames: np.ndarray,
    perms: np.ndarray,
    q_off: np.ndarray,
    r_off: np.ndarray,
    pair_q: np.ndarray,
    pair_r: np.ndarray,
    window: int,
    kappa: float,
    out: np.ndarray,
    out_perm: np.ndarray,
) -> tuple[int, int, int]:
    """Like :func:`dtw_pairs_block`, the minimum over column permutations of the reference.

    ``grams`` ``(P, Fq_block, Fr_block)``: ``grams[p]`` holds ``<a'_f, pi_p(b)'_g>``, the dot
    products with the reference frames permuted by ``perms[p]`` (``(P, d)`` int64 column
    indices, ``pi_p(b) = b[perms[p]]``), all frames centred on a mean that every permutation
    leaves unchanged, so that the squared norms ``r_norm`` hold for every ``p``. For each pair,
    ``out`` receives ``min_p DTW(a, pi_p(b))`` and ``out_perm`` the first ``p`` reaching it.
    Each permutation's programme is :func:`dtw_pairs_block`'s, row for row (the same
    :func:`_dp_row`), so one permutation gives that kernel's distances bit for bit.

    Exact: a permutation's dynamic programme stops as soon as the minimum of a row exceeds the
    best cumulative cost so far (every path crosses every row and costs are non-negative, so
    that permutation cannot win); ties keep the lower ``p``.

    Returns ``(evaluations, cells, exact_cells)``; ``evaluations`` counts pairs (not pairs x
    permutations), ``cells`` every local cost used, abandoned programmes included.
    """
    n_perm = perms.shape[0]
    n_exact = 0
    n_cells = 0
    prev, cur = _dp_buffers(r_off, pair_r)
    for p in range(pair_q.shape[0]):
        qs, ta, rs, tb = _pair_span(q_off, r_off, pair_q[p], pair_r[p])
        best = np.inf
        best_k = 0
        for k in range(n_perm):
            prev[: tb + 1] = np.inf
            prev[0] = 0.0
            abandoned = False
            for i in range(ta):
                lo, hi = _band(i, ta, tb, window)
                row_min, e = _dp_row(grams[k], qs + i - qf0, rs - rf0, q_norm[qs + i], r_norm,
                                     rs, q_frames, r_frames, qs + i, perms[k], lo, hi, kappa,
                                     prev, cur[: tb + 1])
                n_exact += e
                n_cells += hi - lo + 1
                prev, cur = cur, prev
                if row_min > best:
                    abandoned = True
                    break
            if not abandoned and prev[tb] < best:
                best = prev[tb]
                best_k = k
        out[p] = np.sqrt(best)
        out_perm[p] = best_k
    return pair_q.shape[0], n_cells, n_exact
