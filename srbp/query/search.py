"""Exact top-k DTW search over a library of sequences: lower bounds first, then early abandoning.

The distance is the one of :mod:`srbp.dtw` (squared Euclidean local cost, steps (i-1, j),
(i, j-1), (i-1, j-1), both ends anchored, square root of the minimal cumulative cost;
dtaidistance's window convention), minimised over a list of *column permutations* of the
query (person orderings: a feature column of person A is the matching column of person B in
the swapped order; the identity alone = ordered people). The search is the UCR-suite recipe
(Rakthanmanon et al., KDD 2012), adapted to multivariate sequences of different lengths:

1. **LB_Kim** for every library sequence: the first and the last cells are on every warping
   path, so ``c(q_0, b_0) + c(q_last, b_last)`` bounds the cumulative cost from below
   (one cell if both sequences have one frame). The ``SEED_FACTOR * k`` sequences with the
   smallest LB_Kim are searched first, which gives a k-th best distance to prune against.
   Then, for every sequence whose LB_Kim does not exceed it, the **range bound**: every query
   frame is matched to some frame of the sequence, so the squared distance of each query
   value to the sequence's per-dimension [min, max] range, summed, is a lower bound.
2. **LB_Keogh** (query envelope): every frame ``j`` of a library sequence is matched to some
   query frame ``i`` allowed by the window; with ``U_j`` / ``L_j`` the per-dimension maximum /
   minimum of those query frames, ``sum_j sum_k (distance of b_jk to [L_jk, U_jk])^2`` is a
   lower bound (without a window the envelope is the query's range). Envelopes are computed
   once per distinct library length. Computed for every sequence whose bound so far does not
   exceed the k-th best; each bound is abandoned as soon as it does.
3. The remaining sequences are visited in ascending lower-bound order; the visit stops once the
   bound exceeds the current k-th best. DTW runs row by row over the library sequence's frames
   and **abandons early** once the row minimum plus the LB_Keogh terms of the rows still to do
   exceeds the k-th best.

Every bound is scaled by ``1 - 1e-9`` before it prunes (a margin for rounding), and a sequence
is pruned only when its bound is strictly above the k-th best, so the result is exactly the
brute-force top k (ties: smaller library index first); tested against a brute-force
reference (``tests/query/reference_dtw.py``).
Library frames may be stored as float32 (half the memory): the distances are then those of
the float32 values, within ~1e-7 relative of the float64 ones.

Parallelism: the bound passes run on ``numba`` threads (``numba.set_num_threads``); the DTW
visit is sequential (it is what the bounds make small).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from srbp.dtw.matrix import validate_window
from srbp.dtw.recurrence import band, frame_cost, frame_row
from srbp.errors import DTWInputError

#: bounds are multiplied by this before they prune (rounding margin)
LB_MARGIN = 1.0 - 1e-9
#: the search starts with the DTW of the SEED_FACTOR * k sequences of smallest LB_Kim
SEED_FACTOR = 32


@dataclass
class Library:
    """Sequences stacked for search: ``frames`` (F, d) float32 or float64, ``offsets`` (n + 1,)
    int64 (sequence ``s`` is ``frames[offsets[s]:offsets[s + 1]]``)."""

    frames: np.ndarray
    offsets: np.ndarray
    ids: list[str] | None = None
    #: (n, d) per-sequence, per-dimension minimum and maximum (same dtype as ``frames``)
    seq_min: np.ndarray | None = None
    seq_max: np.ndarray | None = None
    _length_ids: np.ndarray | None = field(default=None, repr=False)
    _lengths: np.ndarray | None = field(default=None, repr=False)

    @classmethod
    def from_sequences(cls, seqs: Sequence[np.ndarray], ids: Sequence[str] | None = None,
                       dtype: type = np.float32) -> Library:
        """Stack ``seqs`` ((T_i, d) arrays, finite, T_i >= 1) as ``dtype``."""
        if not len(seqs):
            raise DTWInputError("the library holds no sequence")
        d = np.asarray(seqs[0]).shape[1]
        lengths = np.array([len(s) for s in seqs], dtype=np.int64)
        offsets = np.zeros(len(seqs) + 1, dtype=np.int64)
        np.cumsum(lengths, out=offsets[1:])
        frames = np.empty((offsets[-1], d), dtype=dtype)
        for i, s in enumerate(seqs):
            s = np.asarray(s)
            if s.ndim != 2 or s.shape[1] != d or len(s) == 0:
                raise DTWInputError(f"library sequence {i}: shape {s.shape}, expected (T, {d})")
            frames[offsets[i]:offsets[i + 1]] = s
        if not np.isfinite(frames).all():
            raise DTWInputError("library sequences contain NaN or infinite values")
        return cls.from_packed(frames, offsets, ids)

    @classmethod
    def from_packed(cls, frames: np.ndarray, offsets: np.ndarray,
                    ids: Sequence[str] | None = None) -> Library:
        """From stacked ``frames`` (F, d) and ``offsets`` (n + 1,) (not copied)."""
        offsets = np.asarray(offsets, dtype=np.int64)
        if (np.diff(offsets) < 1).any():
            raise DTWInputError("library sequences must have at least one frame")
        mn = np.minimum.reduceat(frames, offsets[:-1], axis=0)
        mx = np.maximum.reduceat(frames, offsets[:-1], axis=0)
        return cls(frames, offsets, list(ids) if ids is not None else None, mn, mx)

    @property
    def n(self) -> int:
        return len(self.offsets) - 1

    @property
    def dim(self) -> int:
        return int(self.frames.shape[1])

    @property
    def nbytes(self) -> int:
        """Memory of the stacked frames, offsets and per-sequence ranges, bytes."""
        return int(self.frames.nbytes + self.offsets.nbytes + self.seq_min.nbytes
                   + self.seq_max.nbytes)

    def lengths(self) -> np.ndarray:
        if self._lengths is None:
            self._lengths = np.diff(self.offsets)
        return self._lengths

    def length_ids(self) -> tuple[np.ndarray, np.ndarray]:
        """``(distinct lengths (m,), index of each sequence's length (n,))``."""
        if self._length_ids is None:
            self._length_ids = np.unique(self.lengths(), return_inverse=True)[1].astype(np.int64)
        return np.unique(self.lengths()), self._length_ids

    def sequence(self, i: int) -> np.ndarray:
        return self.frames[self.offsets[i]:self.offsets[i + 1]]


@dataclass
class SearchResult:
    """Top k: ``index`` (k,) library indices by ascending distance, ``distance`` (k,) float64,
    ``perm`` (k,) index of the matching column permutation; work counts in ``stats``."""

    index: np.ndarray
    distance: np.ndarray
    perm: np.ndarray
    stats: dict[str, float]


# --------------------------------------------------------------------------- numba kernels
@njit(cache=True, nogil=True)
def _envelopes(q: np.ndarray, lengths: np.ndarray, window: int, up: np.ndarray,
               lo: np.ndarray) -> None:
    """Query envelope per library length: ``up[m, j]`` / ``lo[m, j]`` (d,) = max / min of the
    query frames a library frame ``j`` of a sequence of length ``lengths[m]`` may match."""
    ta = q.shape[0]
    d = q.shape[1]
    for m in range(lengths.shape[0]):
        tb = lengths[m]
        for j in range(tb):
            i0, i1 = band(j, tb, ta, window)
            for k in range(d):
                hi = q[i0, k]
                lw = q[i0, k]
                for i in range(i0 + 1, i1 + 1):
                    v = q[i, k]
                    if v > hi:
                        hi = v
                    if v < lw:
                        lw = v
                up[m, j, k] = hi
                lo[m, j, k] = lw


@njit(cache=True, parallel=True)
def _lb_kim(qs: np.ndarray, frames: np.ndarray, offsets: np.ndarray, out: np.ndarray) -> None:
    """``out[p, c]``: LB_Kim of permuted query ``qs[p]`` (T, d) against library sequence c."""
    n = offsets.shape[0] - 1
    ta = qs.shape[1]
    for c in prange(n):
        s = offsets[c]
        e = offsets[c + 1] - 1
        for p in range(qs.shape[0]):
            q = qs[p]
            v = frame_cost(q, 0, frames, s)
            if ta > 1 or e > s:
                v += frame_cost(q, ta - 1, frames, e)
            out[p, c] = v


@njit(cache=True, nogil=True, inline="always")
def _outside(v: float, lw: float, hi: float) -> float:
    """Squared distance of ``v`` to the interval ``[lw, hi]`` (0 inside)."""
    if v > hi:
        diff = v - hi
        return diff * diff
    if v < lw:
        diff = lw - v
        return diff * diff
    return 0.0


@njit(cache=True, nogil=True)
def _keogh_row(frames: np.ndarray, f: int, up: np.ndarray, lo: np.ndarray, m: int,
               j: int) -> float:
    """LB_Keogh term of library frame ``f`` (row ``j`` of a sequence of length id ``m``)."""
    s = 0.0
    for k in range(frames.shape[1]):
        s += _outside(frames[f, k], lo[m, j, k], up[m, j, k])
    return s


@njit(cache=True, nogil=True)
def _lb_range(q: np.ndarray, mn: np.ndarray, mx: np.ndarray, c: int, thr: float,
              margin: float) -> float:
    """LB of the query frames against library sequence c's overall range [mn_c, mx_c]
    (every query frame is matched to some frame of c), abandoned above ``thr``."""
    acc = 0.0
    for i in range(q.shape[0]):
        for k in range(q.shape[1]):
            acc += _outside(q[i, k], mn[c, k], mx[c, k])
        if acc * margin > thr:
            break
    return acc


@njit(cache=True, parallel=True)
def _lb(qs: np.ndarray, kim: np.ndarray, frames: np.ndarray, offsets: np.ndarray,
        mn: np.ndarray, mx: np.ndarray, lid: np.ndarray, up: np.ndarray, lo: np.ndarray,
        thr: float, margin: float, out: np.ndarray, keogh_done: np.ndarray,
        range_done: np.ndarray) -> None:
    """``out[c]`` = min over permutations of max(LB_Kim, LB_range, LB_Keogh) * margin; each
    later bound is skipped (or abandoned) once the bound so far exceeds ``thr``."""
    n = offsets.shape[0] - 1
    P = kim.shape[0]
    for c in prange(n):
        best = np.inf
        s = offsets[c]
        tb = offsets[c + 1] - s
        m = lid[c]
        done = 0
        rdone = 0
        for p in range(P):
            v = kim[p, c]
            if v * margin <= thr:
                r = _lb_range(qs[p], mn, mx, c, thr, margin)
                rdone += 1
                if r > v:
                    v = r
            if v * margin <= thr:
                acc = 0.0
                for j in range(tb):
                    acc += _keogh_row(frames, s + j, up[p], lo[p], m, j)
                    if acc * margin > thr:
                        break
                if acc > v:
                    v = acc
                done += 1
            if v < best:
                best = v
        out[c] = best * margin
        keogh_done[c] = done
        range_done[c] = rdone


@njit(cache=True, nogil=True)
def _dtw_abandon(q: np.ndarray, frames: np.ndarray, s: int, tb: int, up: np.ndarray,
                 lo: np.ndarray, m: int, window: int, thr: float, margin: float,
                 row: np.ndarray, prev: np.ndarray, cur: np.ndarray) -> float:
    """Cumulative DTW cost of library frames ``s .. s + tb - 1`` against ``q`` (rows = library
    frames, columns = query frames: the same cells and sums as :func:`srbp.dtw.kernel.
    dtw_direct`, transposed), ``inf`` once it certainly exceeds ``thr``. ``row`` (tb + 1,),
    ``prev`` and ``cur`` (T_q + 1,): work buffers."""
    ta = q.shape[0]
    # row[j] = sum of the LB_Keogh terms of library rows j+1 .. tb-1
    acc = 0.0
    for j in range(tb - 1, -1, -1):
        row[j] = acc
        acc += _keogh_row(frames, s + j, up, lo, m, j)
    prev[: ta + 1] = np.inf
    prev[0] = 0.0
    for j in range(tb):
        i0, i1 = band(j, tb, ta, window)
        rmin = frame_row(frames, s + j, q, 0, i0, i1, prev, cur)
        if (rmin + row[j] * margin) > thr:
            return np.inf
        prev, cur = cur, prev
    return prev[ta]


@njit(cache=True, parallel=True)
def _dtw_batch(qs: np.ndarray, frames: np.ndarray, offsets: np.ndarray, lid: np.ndarray,
               up: np.ndarray, lo: np.ndarray, window: int, cands: np.ndarray, thr: float,
               margin: float, cost: np.ndarray, perm: np.ndarray, started: np.ndarray,
               completed: np.ndarray) -> None:
    """For each candidate ``cands[b]``: the minimal cumulative DTW cost over the permuted
    queries, or ``inf`` when every permutation certainly exceeds ``thr`` (early abandoning);
    ``perm[b]`` the permutation that gave it; per-candidate DTW counts."""
    ta = qs.shape[1]
    for b in prange(cands.shape[0]):
        c = cands[b]
        s = offsets[c]
        tb = offsets[c + 1] - s
        row = np.empty(tb + 1)
        prev = np.empty(ta + 1)
        cur = np.empty(ta + 1)
        best = np.inf
        bp = -1
        n_started = 0
        n_done = 0
        for p in range(qs.shape[0]):
            t = thr if best > thr else best
            n_started += 1
            v = _dtw_abandon(qs[p], frames, s, tb, up[p], lo[p], lid[c], window, t, margin,
                             row, prev, cur)
            if v == np.inf:
                continue
            n_done += 1
            if v < best:
                best = v
                bp = p
        cost[b] = best
        perm[b] = bp
        started[b] = n_started
        completed[b] = n_done


class _TopK:
    """The k best (squared cost, index, permutation) seen so far, ties by index."""

    def __init__(self, k: int, cap: float = np.inf) -> None:
        self.k = k
        self.cost = np.full(k, cap)
        self.index = np.full(k, np.iinfo(np.int64).max, dtype=np.int64)
        self.perm = np.full(k, -1, dtype=np.int64)

    @property
    def threshold(self) -> float:
        return float(self.cost[-1])

    @property
    def full(self) -> bool:
        """Whether k sequences were found (no placeholder of the initial cap is left)."""
        return bool((self.index != np.iinfo(np.int64).max).all())

    def merge(self, cost: np.ndarray, index: np.ndarray, perm: np.ndarray) -> None:
        keep = np.isfinite(cost)
        c = np.concatenate([self.cost, cost[keep]])
        i = np.concatenate([self.index, index[keep]])
        p = np.concatenate([self.perm, perm[keep]])
        order = np.lexsort((i, c))[: self.k]
        self.cost, self.index, self.perm = c[order], i[order], p[order]


# --------------------------------------------------------------------------- API
def _queries(query: np.ndarray, perms: Sequence[np.ndarray] | None, d: int) -> np.ndarray:
    q = np.asarray(query, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != d or len(q) == 0:
        raise DTWInputError(f"query of shape {q.shape}, the library has dimension {d}")
    if not np.isfinite(q).all():
        raise DTWInputError("query contains NaN or infinite values")
    if perms is None:
        perms = [np.arange(d)]
    out = []
    for p in perms:
        p = np.asarray(p, dtype=np.int64)
        if sorted(p.tolist()) != list(range(d)):
            raise DTWInputError(f"a person permutation must permute the {d} columns")
        out.append(q[:, p])
    return np.ascontiguousarray(np.stack(out))


@dataclass
class _Search:
    """One query's search state: the permuted queries ``qs`` (P, T, d), their envelopes per
    library length, the DTW counts and the top k so far."""

    library: Library
    qs: np.ndarray
    window: int
    top: _TopK
    up: np.ndarray = field(init=False)
    lo: np.ndarray = field(init=False)
    lid: np.ndarray = field(init=False)
    counts: np.ndarray = field(init=False)  # DTW started, completed

    def __post_init__(self) -> None:
        n_perm, _ta, d = self.qs.shape
        lengths, self.lid = self.library.length_ids()
        maxlen = int(lengths.max())
        self.up = np.empty((n_perm, len(lengths), maxlen, d))
        self.lo = np.empty((n_perm, len(lengths), maxlen, d))
        for p in range(n_perm):
            _envelopes(self.qs[p], lengths, self.window, self.up[p], self.lo[p])
        self.counts = np.zeros(2, dtype=np.int64)

    def run(self, cands: np.ndarray, thr: float) -> None:
        """DTW of the candidates ``cands`` (abandoned above ``thr``), merged into the top k."""
        b = len(cands)
        cost = np.empty(b)
        perm = np.empty(b, dtype=np.int64)
        started = np.empty(b, dtype=np.int64)
        completed = np.empty(b, dtype=np.int64)
        lib = self.library
        _dtw_batch(self.qs, lib.frames, lib.offsets, self.lid, self.up, self.lo, self.window,
                   cands, thr, LB_MARGIN, cost, perm, started, completed)
        self.counts[0] += started.sum()
        self.counts[1] += completed.sum()
        self.top.merge(cost, cands, perm)

    def bounds(self, kim: np.ndarray, thr: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(lower bound (n,), LB_Keogh computed (n,), range bound computed (n,))`` of every
        library sequence against ``thr`` (:func:`_lb`)."""
        lib = self.library
        lb = np.empty(lib.n)
        keogh_done = np.empty(lib.n, dtype=np.int64)
        range_done = np.empty(lib.n, dtype=np.int64)
        _lb(self.qs, kim, lib.frames, lib.offsets, lib.seq_min, lib.seq_max, self.lid, self.up,
            self.lo, thr, LB_MARGIN, lb, keogh_done, range_done)
        return lb, keogh_done, range_done

    def visit(self, order: np.ndarray, lb: np.ndarray) -> None:
        """DTW of the sequences ``order`` (ascending bound ``lb``) in batches, each run in
        parallel with the threshold of the batch's start (a looser threshold only prunes
        less); stops once the bound exceeds the k-th best."""
        pos, batch = 0, 32
        while pos < len(order):
            thr = self.top.threshold
            chunk = order[pos:pos + batch]
            chunk = chunk[lb[chunk] <= thr]
            if not len(chunk):
                break
            self.run(chunk, thr)
            pos += batch
            batch = min(batch * 2, 2048)


def _stats(search: _Search, keogh_done: np.ndarray, range_done: np.ndarray,
           times: list[float]) -> dict[str, float]:
    """The work counts and the times of the steps (``times``: the clock at the start, after
    the envelopes, LB_Kim, the seed DTWs, the bounds, the visit)."""
    pairs = search.library.n * search.qs.shape[0]
    started, completed = int(search.counts[0]), int(search.counts[1])
    t0, t_env, t_kim, t_seed, t_lb, t_end = times
    return {
        "sequences": search.library.n,
        "permutations": search.qs.shape[0],
        "pairs": pairs,
        "lb_range_computed": int(range_done.sum()),
        "lb_keogh_computed": int(keogh_done.sum()),
        "dtw_started": started,
        "dtw_abandoned": started - completed,
        "dtw_completed": completed,
        "share_dtw_pruned": 1.0 - float(started) / pairs,
        "share_full_dtw_avoided": 1.0 - float(completed) / pairs,
        "seconds": t_end - t0,
        "seconds_envelopes": t_env - t0,
        "seconds_lb_kim": t_kim - t_env,
        "seconds_seed_dtw": t_seed - t_kim,
        "seconds_lb_range_keogh": t_lb - t_seed,
        "seconds_visit_dtw": t_end - t_lb,
    }


def topk(library: Library, query: np.ndarray, k: int = 10, window: int | None = None,
         perms: Sequence[np.ndarray] | None = None, bound: float | None = None
         ) -> SearchResult:
    """The exact ``k`` nearest library sequences of ``query`` (T, d) under DTW.

    ``perms``: column permutations of the query (default: the identity); the distance to a
    library sequence is the minimum over them, and ``SearchResult.perm`` says which matched.
    ``window``: Sakoe-Chiba window in frames (dtaidistance convention), None = no band.
    ``bound``: an upper bound on the k-th smallest distance known beforehand (feature units;
    e.g. from the matrix code's distances, :mod:`srbp.query.engine`): the search abandons
    above it from the start (the seed DTWs too). The result is the same as without it; if
    fewer than ``k`` sequences lie within the bound, the search runs again without it.
    Distances in feature units, ``(k,)`` float64, ascending (ties: smaller index first).
    """
    t0 = time.perf_counter()
    w = validate_window(window)
    qs = _queries(query, perms, library.dim)
    n = library.n
    k = min(int(k), n)
    if k < 1:
        raise DTWInputError(f"k must be >= 1, got {k}")
    if bound is not None and not float(bound) >= 0.0:
        raise DTWInputError(f"bound must be a distance >= 0, got {bound}")
    cap = np.inf if bound is None else float(bound) ** 2
    search = _Search(library, qs, w, _TopK(k, cap))
    t_env = time.perf_counter()
    kim = np.empty((qs.shape[0], n))
    _lb_kim(qs, library.frames, library.offsets, kim)
    # seed: the SEED_FACTOR * k smallest LB_Kim, searched exactly (abandoned above the bound
    # only; a few hundred DTWs give a k-th best close to the final one, so the bounds prune
    # more)
    seed = np.argsort(kim.min(axis=0), kind="stable")[: min(n, SEED_FACTOR * k)]
    seed = seed.astype(np.int64)
    t_kim = time.perf_counter()
    search.run(seed, cap)
    thr = search.top.threshold
    t_seed = time.perf_counter()
    lb, keogh_done, range_done = search.bounds(kim, thr)
    lb[seed] = np.inf  # already visited
    t_lb = time.perf_counter()
    cand = np.flatnonzero(lb <= thr)
    search.visit(cand[np.argsort(lb[cand], kind="stable")].astype(np.int64), lb)
    if not search.top.full:  # the bound was below the k-th distance
        return topk(library, query, k, window, perms)
    stats = _stats(search, keogh_done, range_done,
                   [t0, t_env, t_kim, t_seed, t_lb, time.perf_counter()])
    top = search.top
    return SearchResult(top.index, np.sqrt(top.cost), top.perm, stats)
