"""Numba kernels for multivariate DTW: the block kernels of every matrix, the exact reference.

Each kernel runs the one recurrence of :mod:`srbp.dtw.recurrence` over its rows, with local
costs from a BLAS block in :func:`dtw_pairs_block` and :func:`dtw_pairs_block_perm`
(:func:`~srbp.dtw.recurrence.gram_row`), from the frames' differences in :func:`dtw_direct`
(:func:`~srbp.dtw.recurrence.frame_row`).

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

from srbp.dtw.recurrence import band, frame_row, gram_row

#: Version of the DTW definition and kernel: stored distances are reused only under the same
#: value.  Bump it whenever the results of the kernel may change.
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
def dtw_direct_cost(a: np.ndarray, b: np.ndarray, window: int) -> float:
    """Minimal cumulative squared-Euclidean cost between ``a`` (T_a, d) and ``b`` (T_b, d),
    local costs from the frames' differences (no BLAS); ``window <= 0`` means no band."""
    ta = a.shape[0]
    tb = b.shape[0]
    prev = np.empty(tb + 1)
    cur = np.empty(tb + 1)
    prev[: tb + 1] = np.inf
    prev[0] = 0.0
    for i in range(ta):
        lo, hi = band(i, ta, tb, window)
        frame_row(a, i, b, 0, lo, hi, prev, cur)
        prev, cur = cur, prev
    return prev[tb]


@njit(cache=True, nogil=True)
def dtw_direct(a: np.ndarray, b: np.ndarray, window: int) -> float:
    """Exact DTW distance between ``a`` (T_a, d) and ``b`` (T_b, d), costs from differences.

    Reference implementation (no BLAS); ``window <= 0`` means no band.  Returns the distance
    (square root of the minimal cumulative squared-Euclidean cost), in feature units.
    """
    return np.sqrt(dtw_direct_cost(a, b, window))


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
def dtw_pairs_block(gram: np.ndarray, qf0: int, rf0: int, q_norm: np.ndarray,
                    r_norm: np.ndarray, q_frames: np.ndarray, r_frames: np.ndarray,
                    q_off: np.ndarray, r_off: np.ndarray, pair_q: np.ndarray,
                    pair_r: np.ndarray, window: int, kappa: float,
                    out: np.ndarray) -> tuple[int, int, int]:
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
            lo, hi = band(i, ta, tb, window)
            _, e = gram_row(gram, qs + i - qf0, rs - rf0, q_norm[qs + i], r_norm, rs, q_frames,
                           r_frames, qs + i, identity, lo, hi, kappa, prev, cur[: tb + 1])
            n_exact += e
            n_cells += hi - lo + 1
            prev, cur = cur, prev
        out[p] = np.sqrt(prev[tb])
    return pair_q.shape[0], n_cells, n_exact


@njit(cache=True, nogil=True)
def dtw_pairs_block_perm(
    grams: np.ndarray, qf0: int, rf0: int, q_norm: np.ndarray, r_norm: np.ndarray,
    q_frames: np.ndarray, r_frames: np.ndarray, perms: np.ndarray, q_off: np.ndarray,
    r_off: np.ndarray, pair_q: np.ndarray, pair_r: np.ndarray, window: int, kappa: float,
    out: np.ndarray, out_perm: np.ndarray,
) -> tuple[int, int, int]:
    """Like :func:`dtw_pairs_block`, the minimum over column permutations of the reference.

    ``grams`` ``(P, Fq_block, Fr_block)``: ``grams[p]`` holds ``<a'_f, pi_p(b)'_g>``, the dot
    products with the reference frames permuted by ``perms[p]`` (``(P, d)`` int64 column
    indices, ``pi_p(b) = b[perms[p]]``), all frames centred on a mean that every permutation
    leaves unchanged, so that the squared norms ``r_norm`` hold for every ``p``. For each pair,
    ``out`` receives ``min_p DTW(a, pi_p(b))`` and ``out_perm`` the first ``p`` reaching it.
    Each permutation's programme is :func:`dtw_pairs_block`'s, row for row (the same
    :func:`srbp.dtw.recurrence.gram_row`), so one permutation gives that kernel's distances
    bit for bit.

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
                lo, hi = band(i, ta, tb, window)
                row_min, e = gram_row(grams[k], qs + i - qf0, rs - rf0, q_norm[qs + i], r_norm,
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
