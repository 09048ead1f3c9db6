"""In-memory DTW distance matrices: :func:`distance_matrix` and :func:`cross_distances`.

Frames of many sequences are stacked, centred on a common mean, and multiplied block-wise with
one BLAS call per block; the DP then runs in the numba kernel :func:`dtw_pairs_block`, which
recomputes exactly every cell at risk of cancellation (see :mod:`srbp.dtw.kernel`).  Blocks run
on ``n_jobs`` Python threads (the kernel releases the GIL) with BLAS limited to one thread each,
so exactly ``n_jobs`` cores are busy.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass, field

import numpy as np
from threadpoolctl import threadpool_limits

from srbp.dtw.kernel import cancellation_kappa, dtw_pairs_block, dtw_pairs_block_perm
from srbp.dtw.people import inverse_indices
from srbp.errors import DTWInputError

#: Frames per block on the query side and on the reference side of one BLAS product
#: (the product block is at most ``BLOCK_Q_FRAMES * BLOCK_R_FRAMES * 8`` bytes = 16 MiB).
BLOCK_Q_FRAMES = 512
BLOCK_R_FRAMES = 4096
#: Sequences of one grid group: BLAS products never span two groups of this many consecutive
#: sequences, so that a distance does not depend on which other sequences share its tile
#: (a BLAS result depends on the shape of the product it is part of). Tiles whose side is a
#: multiple of it (``srbp.dtw.tiles``) therefore give bit-identical matrices.
GRID_SEQUENCES = 32


@dataclass
class DTWStats:
    """Counts of the work done by one or more calls (thread-safe accumulation)."""

    evaluations: int = 0
    cells: int = 0
    exact_cells: int = 0
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False, compare=False)

    def add(self, evaluations: int, cells: int, exact_cells: int) -> None:
        """Add the counts of one block."""
        with self._lock:
            self.evaluations += int(evaluations)
            self.cells += int(cells)
            self.exact_cells += int(exact_cells)


@dataclass
class Packed:
    """Sequences stacked into one frame array.

    ``frames`` (F, d) original float64 frames; ``offsets`` (n + 1,) int64, sequence ``s`` is
    ``frames[offsets[s]:offsets[s + 1]]``.
    """

    frames: np.ndarray
    offsets: np.ndarray

    @property
    def n(self) -> int:
        """Number of sequences."""
        return len(self.offsets) - 1

    @property
    def dim(self) -> int:
        """Feature dimension ``d``."""
        return self.frames.shape[1]

    def lengths(self) -> np.ndarray:
        """(n,) int64 sequence lengths in frames."""
        return np.diff(self.offsets)


def validate_window(window: int | None) -> int:
    """Kernel window code: ``None`` -> 0 (no band); else an int >= 1 (dtaidistance convention)."""
    if window is None:
        return 0
    if isinstance(window, bool) or int(window) != window or window < 1:
        raise DTWInputError(f"window must be None or an integer >= 1 (frames), got {window!r}")
    return int(window)


def pack(seqs: Sequence[np.ndarray], dim: int | None = None, what: str = "sequence") -> Packed:
    """Validate and stack sequences of shape (T_i, d) (1-D arrays are taken as d = 1).

    Raises :class:`~srbp.errors.DTWInputError` naming the index of the first sequence that is
    empty, of the wrong dimension, or contains NaN / infinite values.
    """
    arrays = []
    for idx, s in enumerate(seqs):
        a = np.asarray(s, dtype=np.float64)
        if a.ndim == 1:
            a = a[:, None]
        if a.ndim != 2 or a.shape[0] == 0:
            raise DTWInputError(f"{what} {idx}: expected a non-empty (T, d) array, got {a.shape}")
        if dim is None:
            dim = a.shape[1]
        if a.shape[1] != dim:
            raise DTWInputError(f"{what} {idx}: dimension {a.shape[1]} != {dim}")
        if not np.isfinite(a).all():
            kind = "NaN" if np.isnan(a).any() else "infinite values"
            raise DTWInputError(f"{what} {idx} contains {kind}")
        arrays.append(a)
    lengths = np.array([a.shape[0] for a in arrays], dtype=np.int64)
    offsets = np.zeros(len(arrays) + 1, dtype=np.int64)
    np.cumsum(lengths, out=offsets[1:])
    frames = (
        np.ascontiguousarray(np.concatenate(arrays, axis=0)) if arrays else np.zeros((0, dim or 0))
    )
    return Packed(frames, offsets)


def _groups(lengths: np.ndarray, max_frames: int) -> list[tuple[int, int]]:
    """Split sequences into consecutive groups ``[s0, s1)`` of at most ``max_frames`` frames
    (a single longer sequence forms its own group)."""
    out = []
    start, acc = 0, 0
    for s, t in enumerate(lengths):
        if acc and acc + t > max_frames:
            out.append((start, s))
            start, acc = s, 0
        acc += int(t)
    if acc:
        out.append((start, len(lengths)))
    return out


def _grid_groups(lengths: np.ndarray, max_frames: int) -> list[tuple[int, int]]:
    """Groups of :data:`GRID_SEQUENCES` consecutive sequences, each split by :func:`_groups`
    into parts of at most ``max_frames`` frames: the split depends on a grid group's own
    sequences only."""
    out = []
    for g0 in range(0, len(lengths), GRID_SEQUENCES):
        g1 = min(g0 + GRID_SEQUENCES, len(lengths))
        out += [(g0 + a, g0 + b) for a, b in _groups(lengths[g0:g1], max_frames)]
    return out


def _run_blocks(tasks: list, n_jobs: int) -> None:
    if n_jobs == 1 or len(tasks) <= 1:
        for t in tasks:
            t()
        return
    with ThreadPoolExecutor(max_workers=n_jobs) as ex:
        for f in [ex.submit(t) for t in tasks]:
            f.result()


def _centred(q: Packed, r: Packed, symmetric: bool, center: np.ndarray | None,
             adjust=None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Frames centred for the Gram products: ``(qc, q_norm, rc, r_norm)``, the centred frames
    (F, d) and their squared norms (F,) of ``q`` and ``r`` (the same arrays if ``symmetric``).
    The centre is ``center`` (d,) or the mean of all frames, mapped by ``adjust`` if given
    (people unordered: :func:`orbit_mean`)."""
    if center is None:
        all_frames = q.frames if symmetric else np.concatenate([q.frames, r.frames])
        center = all_frames.mean(axis=0)
    mu = np.asarray(center, dtype=np.float64)
    if adjust is not None:
        mu = adjust(mu)
    qc, q_norm = _centre(q.frames, mu)
    if symmetric:
        return qc, q_norm, qc, q_norm
    return (qc, q_norm, *_centre(r.frames, mu))


def _centre(frames: np.ndarray, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(frames - mu, squared norms)``: (F, d) and (F,) float64."""
    c = frames - mu
    return c, np.einsum("ij,ij->i", c, c)


@dataclass(frozen=True)
class References:
    """A reference set prepared once for many :func:`cross_distances` calls (a query library):
    the packed sequences, the centre (d,) (averaged over the column orbits of ``perms``), the
    centred frames (F, d) with their squared norms (F,), and the reference side of the
    products of :func:`_perm_grams` (``parts``). Distances against it are those of
    :func:`cross_distances` with the same references, ``center`` and ``perms``, bit for bit."""

    packed: Packed
    center: np.ndarray
    rc: np.ndarray
    r_norm: np.ndarray
    perms: np.ndarray | None
    parts: tuple[np.ndarray, ...] | None


def prepare_references(references: Sequence[np.ndarray] | Packed,
                       center: np.ndarray | None = None,
                       perms: np.ndarray | None = None) -> References:
    """:class:`References` of ``references`` ((T_j, d) arrays, or already packed) centred on
    ``center`` (d,) (default: the mean of their frames), with column permutations ``perms``
    (P, d) as in :func:`cross_distances`."""
    r = references if isinstance(references, Packed) else pack(references, what="reference")
    perms = check_perms(perms, r.dim)
    mu = r.frames.mean(axis=0) if center is None else np.asarray(center, dtype=np.float64)
    if perms is not None:
        mu = orbit_mean(mu, perms)
    rc, r_norm = _centre(r.frames, mu)
    parts = None if perms is None else _reference_parts(rc, perms)
    return References(r, mu, rc, r_norm, perms, parts)


def _block_pairs(qg: tuple[int, int], rg: tuple[int, int],
                 symmetric: bool) -> tuple[np.ndarray, np.ndarray]:
    """The (query, reference) sequence pairs of the block ``qg`` x ``rg``: ``(pq, pr)`` int64,
    row-major; ``symmetric``: only those above the diagonal (``pq < pr``)."""
    pq, pr = np.meshgrid(np.arange(qg[0], qg[1]), np.arange(rg[0], rg[1]), indexing="ij")
    pq, pr = pq.ravel(), pr.ravel()
    if symmetric:
        keep = pq < pr
        pq, pr = pq[keep], pr[keep]
    return pq, pr


def _run_grid(block: Callable[..., None], q: Packed, r: Packed, r_frames: int,
              symmetric: bool, n_jobs: int, limit_blas: bool) -> None:
    """Run ``block(pq, pr, qf0, qf1, rf0, rf1)`` for every block of the grid (query groups of
    :data:`BLOCK_Q_FRAMES`, reference groups of ``r_frames`` frames: :func:`_grid_groups`;
    ``symmetric``: those not entirely below the diagonal) that holds pairs (``pq``, ``pr``:
    :func:`_block_pairs`; frames ``qf0:qf1`` of ``q``, ``rf0:rf1`` of ``r``), on ``n_jobs``
    threads, BLAS held to one thread unless ``limit_blas`` is false (the caller has limited
    it)."""

    def run(qg: tuple[int, int], rg: tuple[int, int]) -> None:
        pq, pr = _block_pairs(qg, rg, symmetric)
        if len(pq):
            block(pq, pr, q.offsets[qg[0]], q.offsets[qg[1]], r.offsets[rg[0]],
                  r.offsets[rg[1]])

    q_groups = _grid_groups(q.lengths(), BLOCK_Q_FRAMES)
    r_groups = _grid_groups(r.lengths(), r_frames)
    tasks = [lambda qg=qg, rg=rg: run(qg, rg) for qg in q_groups for rg in r_groups
             if not (symmetric and rg[1] <= qg[0])]
    with threadpool_limits(limits=1, user_api="blas") if limit_blas else nullcontext():
        _run_blocks(tasks, n_jobs)


def _checked_window(q: Packed, r: Packed, window: int | None, n_jobs: int) -> int:
    """The kernel window code of ``window`` once the arguments are checked (``n_jobs >= 1``,
    the same dimension on both sides when neither is empty)."""
    if n_jobs < 1:
        raise DTWInputError(f"n_jobs must be >= 1, got {n_jobs}")
    w = validate_window(window)
    if q.n and r.n and q.dim != r.dim:
        raise DTWInputError(f"query dimension {q.dim} != reference dimension {r.dim}")
    return w


def compute_pairs(
    q: Packed,
    r: Packed,
    symmetric: bool,
    window: int | None,
    n_jobs: int = 1,
    stats: DTWStats | None = None,
    limit_blas: bool = True,
    center: np.ndarray | None = None,
    refs: References | None = None,
) -> np.ndarray:
    """DTW distances between all sequences of ``q`` and ``r``.

    If ``symmetric`` (``q`` and ``r`` are the same set), only pairs ``i < j`` are computed and
    mirrored, and the diagonal is 0.  Returns (q.n, r.n) float64 distances (feature units).
    ``limit_blas=False`` leaves the BLAS thread count to the caller (already limited).
    ``center`` (d,): the frame mean the products are centred on (default: the mean of the
    frames of ``q`` and ``r``); a tiled matrix passes the whole matrix's, so that with the
    grid groups (:data:`GRID_SEQUENCES`) no distance depends on the tile layout. ``refs``: the
    references prepared beforehand (:class:`References`; ``r`` is then its packed sequences).
    """
    w = _checked_window(q, r, window, n_jobs)
    out = np.zeros((q.n, r.n), dtype=np.float64)
    if q.n == 0 or r.n == 0:
        return out
    stats = stats if stats is not None else DTWStats()
    kappa = cancellation_kappa(q.dim)
    qc, q_norm, rc, r_norm = (_centred(q, r, symmetric, center) if refs is None
                              else (*_centre(q.frames, refs.center), refs.rc, refs.r_norm))

    def block(pq: np.ndarray, pr: np.ndarray, qf0: int, qf1: int, rf0: int, rf1: int) -> None:
        gram = qc[qf0:qf1] @ rc[rf0:rf1].T
        res = np.empty(len(pq))
        counts = dtw_pairs_block(
            gram, qf0, rf0, q_norm, r_norm, q.frames, r.frames,
            q.offsets, r.offsets, pq, pr, w, kappa, res,
        )  # fmt: skip
        stats.add(*counts)
        out[pq, pr] = res
        if symmetric:
            out[pr, pq] = res

    _run_grid(block, q, r, BLOCK_R_FRAMES, symmetric, n_jobs, limit_blas)
    return out


def check_perms(perms: np.ndarray | None, dim: int) -> np.ndarray | None:
    """``perms`` as a ``(P, dim)`` int64 array of column permutations whose row 0 is the
    identity (``None`` stays ``None``); ``DTWInputError`` otherwise."""
    if perms is None:
        return None
    arr = np.ascontiguousarray(np.asarray(perms, dtype=np.int64))
    if arr.ndim != 2 or arr.shape[1] != dim or arr.shape[0] < 1:
        raise DTWInputError(f"perms must be (P, {dim}) column indices, got {arr.shape}")
    ident = np.arange(dim)
    if not np.array_equal(arr[0], ident):
        raise DTWInputError("perms[0] must be the identity permutation")
    for row in arr:
        if not np.array_equal(np.sort(row), ident):
            raise DTWInputError("every row of perms must be a permutation of the columns")
    return arr


def orbit_mean(mu: np.ndarray, perms: np.ndarray) -> np.ndarray:
    """``mu`` (d,) averaged over each orbit of the columns under ``perms`` (P, d): a vector with
    ``out[perms[p]] == out`` exactly for every ``p``."""
    d = len(mu)
    parent = np.arange(d)

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for row in perms:
        for j, k in enumerate(row.tolist()):
            a, b = find(j), find(k)
            if a != b:
                parent[max(a, b)] = min(a, b)
    roots = np.array([find(j) for j in range(d)])
    sums = np.bincount(roots, weights=mu, minlength=d)
    counts = np.bincount(roots, minlength=d)
    return sums[roots] / counts[roots]


def involution_split(pi: np.ndarray):
    """For a column permutation ``pi`` with ``pi[pi] = identity`` (exchanging two people), the
    map ``X -> (X_plus, X_minus)`` onto the eigenspaces of ``pi`` (orthonormal: a fixed column
    is kept, a pair of exchanged columns ``j < pi[j]`` becomes ``(x_j + x_pi(j)) / sqrt 2`` and
    ``(x_j - x_pi(j)) / sqrt 2``), so that ``<a, b> = <a+, b+> + <a-, b->`` and
    ``<a, pi b> = <a+, b+> - <a-, b->``: both grams cost one product of ``d`` columns.
    ``None`` when ``pi`` is not an involution.
    """
    pi = np.asarray(pi)
    j = np.arange(len(pi))
    if not np.array_equal(pi[pi], j):
        return None
    fixed = j[pi == j]
    lo = j[j < pi]
    hi = pi[lo]
    r = 1.0 / np.sqrt(2.0)

    def split(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        plus = np.concatenate([X[:, fixed], (X[:, lo] + X[:, hi]) * r], axis=1)
        minus = (X[:, lo] - X[:, hi]) * r
        return np.ascontiguousarray(plus), np.ascontiguousarray(minus)

    return split


def _reference_parts(rc: np.ndarray, perms: np.ndarray) -> tuple[np.ndarray, ...]:
    """The reference side of :func:`_perm_grams`'s products: ``(plus, minus)`` of
    :func:`involution_split` for two permutations whose second is an involution, else ``rc``
    (F, d) with its columns permuted by each row of ``perms``."""
    split = involution_split(perms[1]) if len(perms) == 2 else None
    if split is not None:
        return split(rc)
    return tuple(rc if k == 0 else np.ascontiguousarray(rc[:, p]) for k, p in enumerate(perms))


def _perm_grams(qc: np.ndarray, rc: np.ndarray, perms: np.ndarray, symmetric: bool,
                r_parts: tuple[np.ndarray, ...] | None = None
                ) -> tuple[Callable[[int, int, int, int], np.ndarray], int]:
    """``(grams, kappa_dim)``: ``grams(qf0, qf1, rf0, rf1)`` the ``(P, qf1 - qf0, rf1 - rf0)``
    dot products of the centred query frames ``qc[qf0:qf1]`` with the centred reference frames
    ``rc[rf0:rf1]`` permuted by each row of ``perms``; ``kappa_dim`` the dimension the
    cancellation threshold is computed for. Two people (one exchange): both grams of a block
    come from one product's worth of BLAS work (:func:`involution_split`; the threshold is
    widened for the extra rounding of the change of basis); more people: one product per
    permutation. ``r_parts``: the reference side (:func:`_reference_parts` of ``rc``) when
    prepared beforehand (:class:`References`)."""
    n_perm = len(perms)
    split = involution_split(perms[1]) if n_perm == 2 else None
    if split is not None:
        q_plus, q_minus = split(qc)
        if symmetric:
            r_plus, r_minus = q_plus, q_minus
        else:
            r_plus, r_minus = r_parts if r_parts is not None else split(rc)

        def grams(qf0: int, qf1: int, rf0: int, rf1: int) -> np.ndarray:
            out = np.empty((n_perm, qf1 - qf0, rf1 - rf0))
            np.matmul(q_plus[qf0:qf1], r_plus[rf0:rf1].T, out=out[0])
            np.matmul(q_minus[qf0:qf1], r_minus[rf0:rf1].T, out=out[1])
            plus = out[0].copy()
            out[0] += out[1]  # <a, b>
            np.subtract(plus, out[1], out=out[1])  # <a, pi b>
            return out

        return grams, 2 * qc.shape[1] + 8
    r_perm = r_parts if r_parts is not None else _reference_parts(rc, perms)

    def grams(qf0: int, qf1: int, rf0: int, rf1: int) -> np.ndarray:
        out = np.empty((n_perm, qf1 - qf0, rf1 - rf0))
        for k in range(n_perm):
            np.matmul(qc[qf0:qf1], r_perm[k][rf0:rf1].T, out=out[k])
        return out

    return grams, qc.shape[1]


def compute_pairs_perm(
    q: Packed,
    r: Packed,
    symmetric: bool,
    window: int | None,
    perms: np.ndarray,
    n_jobs: int = 1,
    stats: DTWStats | None = None,
    limit_blas: bool = True,
    center: np.ndarray | None = None,
    refs: References | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Like :func:`compute_pairs`, the minimum over column permutations of the reference.

    ``perms`` ``(P, d)`` int64 (row 0 the identity; for ``symmetric`` the rows must form a
    group, e.g. :func:`srbp.dtw.people.representation_permutations`). Returns ``(D, W)``:
    ``D[i, j] = min_p DTW(q_i, r_j[:, perms[p]])`` (q.n, r.n) float64 and ``W[i, j]`` (int16)
    the first ``p`` reaching it. In the symmetric case only ``i < j`` is computed; the mirrored
    entry gets the inverse permutation (``D(a, pi b) = D(pi^-1 a, b)``) and the diagonal 0 with
    the identity.

    The frames are centred on the mean of all frames (or ``center`` (d,), a tiled matrix's
    whole-matrix mean) averaged over each orbit of columns (a vector that every permutation
    leaves unchanged, exactly), so one squared norm per frame serves every permutation; blocks
    follow the grid groups of :func:`compute_pairs`, so that tiles whose side is a multiple of
    :data:`GRID_SEQUENCES` give the in-memory matrix bit for bit. The products of a block:
    :func:`_perm_grams`. ``refs`` as in :func:`compute_pairs` (prepared with ``perms``).
    """
    w = _checked_window(q, r, window, n_jobs)
    out = np.zeros((q.n, r.n), dtype=np.float64)
    win = np.zeros((q.n, r.n), dtype=np.int16)
    if q.n == 0 or r.n == 0:
        return out, win
    perms = check_perms(perms, q.dim)
    inverse = inverse_indices(perms) if symmetric else None
    n_perm = len(perms)
    stats = stats if stats is not None else DTWStats()
    if refs is None:
        qc, q_norm, rc, r_norm = _centred(q, r, symmetric, center,
                                          lambda mu: orbit_mean(mu, perms))
        grams, kappa_dim = _perm_grams(qc, rc, perms, symmetric)
    else:
        qc, q_norm = _centre(q.frames, refs.center)
        rc, r_norm = refs.rc, refs.r_norm
        grams, kappa_dim = _perm_grams(qc, rc, perms, False, refs.parts)
    kappa = cancellation_kappa(kappa_dim)

    def block(pq: np.ndarray, pr: np.ndarray, qf0: int, qf1: int, rf0: int, rf1: int) -> None:
        res = np.empty(len(pq))
        best = np.empty(len(pq), dtype=np.int64)
        counts = dtw_pairs_block_perm(
            grams(qf0, qf1, rf0, rf1), qf0, rf0, q_norm, r_norm, q.frames, r.frames, perms,
            q.offsets, r.offsets, pq, pr, w, kappa, res, best,
        )  # fmt: skip
        stats.add(*counts)
        out[pq, pr] = res
        win[pq, pr] = best
        if symmetric:
            out[pr, pq] = res
            win[pr, pq] = inverse[best]

    r_frames = max(BLOCK_Q_FRAMES, BLOCK_R_FRAMES * 2 // max(n_perm, 2))
    _run_grid(block, q, r, r_frames, symmetric, n_jobs, limit_blas)
    return out, win


def distance_matrix(
    seqs: Sequence[np.ndarray],
    window: int | None = None,
    n_jobs: int = 1,
    stats: DTWStats | None = None,
    perms: np.ndarray | None = None,
    return_permutation: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Symmetric matrix of multivariate DTW distances between all pairs of ``seqs``.

    Parameters
    ----------
    seqs : list of (T_i, d) float arrays (1-D arrays are taken as d = 1); no NaN allowed.
    window : Sakoe-Chiba window in frames, dtaidistance's ``window`` convention (``1`` = only
        the diagonal, band widened by the length difference; equals tslearn's
        ``sakoe_chiba_radius = window - 1``); ``None`` = no band.
    n_jobs : number of threads (cores) to use; BLAS is limited accordingly.
    stats : optional :class:`DTWStats` that receives the work counts.
    perms : optional ``(P, d)`` column permutations (row 0 the identity, the rows a group:
        :func:`srbp.dtw.people.representation_permutations`): each entry is then the minimum
        over ``p`` of the DTW distance to the reference with its columns ``perms[p]`` (people
        unordered). Exact, like the plain matrix.
    return_permutation : with ``perms``, also return ``(N, N)`` int16 the winning ``p`` of each
        entry (the first in case of a tie; the mirrored entry holds the inverse permutation).

    Returns
    -------
    (N, N) float64, symmetric, zero diagonal; entry ``[i, j]`` is
    ``sqrt(min_path sum ||a_i - b_j||^2)`` in the units of the features (with ``perms``:
    its minimum over the permutations); with ``return_permutation`` ``(D, W)``.
    """
    p = pack(seqs)
    return _matrix(p, p, True, window, n_jobs, stats, perms, return_permutation)


def cross_distances(
    queries: Sequence[np.ndarray],
    references: Sequence[np.ndarray] | References,
    window: int | None = None,
    n_jobs: int = 1,
    stats: DTWStats | None = None,
    perms: np.ndarray | None = None,
    return_permutation: bool = False,
    center: np.ndarray | None = None,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """DTW distances between every query and every reference sequence.

    ``queries``: list of (T_i, d) arrays, ``references``: list of (T_j, d) arrays (same d).
    ``window``, ``n_jobs``, ``stats``, ``perms`` and ``return_permutation`` as in
    :func:`distance_matrix` (``perms`` permute the references' columns; any set of
    permutations whose row 0 is the identity). ``center`` (d,): the frame mean the products
    are centred on (default: the mean of all frames of both sides); the frame mean of a
    library's matrix gives, with the references in that matrix's order, the products that
    matrix computed (:mod:`srbp.query.engine`). ``references`` may be prepared once
    (:func:`prepare_references`, which then holds the centre and the permutations:
    ``center`` and ``perms`` must be None): the same distances, without centring and
    rearranging the references at every call.
    Returns (len(queries), len(references)) float64 distances in feature units (with
    ``return_permutation``: and the winning permutation's row, int16).
    """
    q = pack(queries, what="query")
    if not isinstance(references, References):
        r = pack(references, dim=q.dim if q.n else None, what="reference")
        return _matrix(q, r, False, window, n_jobs, stats, perms, return_permutation, center)
    if center is not None or perms is not None:
        raise DTWInputError("prepared references hold their centre and permutations")
    return _matrix(q, references.packed, False, window, n_jobs, stats, references.perms,
                   return_permutation, refs=references)


def _matrix(q: Packed, r: Packed, symmetric: bool, window: int | None, n_jobs: int,
            stats: DTWStats | None, perms: np.ndarray | None, return_permutation: bool,
            center: np.ndarray | None = None, refs: References | None = None
            ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """:func:`compute_pairs`, or with ``perms`` :func:`compute_pairs_perm` (and its winning
    permutations when ``return_permutation``); ``refs``: ``r`` prepared (:class:`References`)."""
    if perms is None:
        if return_permutation:
            raise DTWInputError("return_permutation needs perms")
        return compute_pairs(q, r, symmetric=symmetric, window=window, n_jobs=n_jobs,
                             stats=stats, center=center, refs=refs)
    D, W = compute_pairs_perm(q, r, symmetric, window, perms, n_jobs=n_jobs, stats=stats,
                              center=center, refs=refs)
    return (D, W) if return_permutation else D
