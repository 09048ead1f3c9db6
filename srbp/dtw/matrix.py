"""In-memory DTW distance matrices: :func:`distance_matrix` and :func:`cross_distances`.

Frames of many sequences are stacked, centred on a common mean, and multiplied block-wise with
one BLAS call per block; the DP then runs in the numba kernel :func:`dtw_pairs_block`, which
recomputes exactly every cell at risk of cancellation (see :mod:`srbp.dtw.kernel`).  Blocks run
on ``n_jobs`` Python threads (the kernel releases the GIL) with BLAS limited to one thread each,
so exactly ``n_jobs`` cores are busy.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass, field

import numpy as np
from threadpoolctl import threadpool_limits

from srbp.dtw.kernel import cancellation_kappa, dtw_pairs_block
from srbp.errors import DTWInputError

#: Frames per block on the query side and on the reference side of one BLAS product
#: (the product block is at most ``BLOCK_Q_FRAMES * BLOCK_R_FRAMES * 8`` bytes = 16 MiB).
BLOCK_Q_FRAMES = 512
BLOCK_R_FRAMES = 4096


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

    Raises ``ValueError`` naming the index of the first sequence that is empty, of the wrong
    dimension, or contains NaN / infinite values.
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


def _run_blocks(tasks: list, n_jobs: int) -> None:
    if n_jobs == 1 or len(tasks) <= 1:
        for t in tasks:
            t()
        return
    with ThreadPoolExecutor(max_workers=n_jobs) as ex:
        for f in [ex.submit(t) for t in tasks]:
            f.result()


def compute_pairs(
    q: Packed,
    r: Packed,
    symmetric: bool,
    window: int | None,
    n_jobs: int = 1,
    stats: DTWStats | None = None,
    limit_blas: bool = True,
) -> np.ndarray:
    """DTW distances between all sequences of ``q`` and ``r``.

    If ``symmetric`` (``q`` and ``r`` are the same set), only pairs ``i < j`` are computed and
    mirrored, and the diagonal is 0.  Returns (q.n, r.n) float64 distances (feature units).
    ``limit_blas=False`` leaves the BLAS thread count to the caller (already limited).
    """
    if n_jobs < 1:
        raise ValueError(f"n_jobs must be >= 1, got {n_jobs}")
    w = validate_window(window)
    out = np.zeros((q.n, r.n), dtype=np.float64)
    if q.n == 0 or r.n == 0:
        return out
    if q.dim != r.dim:
        raise DTWInputError(f"query dimension {q.dim} != reference dimension {r.dim}")
    stats = stats if stats is not None else DTWStats()
    kappa = cancellation_kappa(q.dim)
    all_frames = q.frames if symmetric else np.concatenate([q.frames, r.frames])
    mu = all_frames.mean(axis=0)
    qc = q.frames - mu
    q_norm = np.einsum("ij,ij->i", qc, qc)
    if symmetric:
        rc, r_norm = qc, q_norm
    else:
        rc = r.frames - mu
        r_norm = np.einsum("ij,ij->i", rc, rc)
    q_groups = _groups(q.lengths(), BLOCK_Q_FRAMES)
    r_groups = _groups(r.lengths(), BLOCK_R_FRAMES)

    def block(qg: tuple[int, int], rg: tuple[int, int]) -> None:
        qi = np.arange(qg[0], qg[1])
        ri = np.arange(rg[0], rg[1])
        pq, pr = np.meshgrid(qi, ri, indexing="ij")
        pq, pr = pq.ravel(), pr.ravel()
        if symmetric:
            keep = pq < pr
            pq, pr = pq[keep], pr[keep]
        if len(pq) == 0:
            return
        qf0, qf1 = q.offsets[qg[0]], q.offsets[qg[1]]
        rf0, rf1 = r.offsets[rg[0]], r.offsets[rg[1]]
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

    tasks = []
    for qg in q_groups:
        for rg in r_groups:
            if symmetric and rg[1] <= qg[0]:
                continue  # block entirely below the diagonal
            tasks.append(lambda qg=qg, rg=rg: block(qg, rg))
    with threadpool_limits(limits=1, user_api="blas") if limit_blas else nullcontext():
        _run_blocks(tasks, n_jobs)
    return out


def distance_matrix(
    seqs: Sequence[np.ndarray],
    window: int | None = None,
    n_jobs: int = 1,
    stats: DTWStats | None = None,
) -> np.ndarray:
    """Symmetric matrix of multivariate DTW distances between all pairs of ``seqs``.

    Parameters
    ----------
    seqs : list of (T_i, d) float arrays (1-D arrays are taken as d = 1); no NaN allowed.
    window : Sakoe-Chiba window in frames, dtaidistance's ``window`` convention (``1`` = only
        the diagonal, band widened by the length difference; equals tslearn's
        ``sakoe_chiba_radius = window - 1``); ``None`` = no band.
    n_jobs : number of threads (cores) to use; BLAS is limited accordingly.
    stats : optional :class:`DTWStats` that receives the work counts.

    Returns
    -------
    (N, N) float64, symmetric, zero diagonal; entry ``[i, j]`` is
    ``sqrt(min_path sum ||a_i - b_j||^2)`` in the units of the features.
    """
    p = pack(seqs)
    return compute_pairs(p, p, symmetric=True, window=window, n_jobs=n_jobs, stats=stats)


def cross_distances(
    queries: Sequence[np.ndarray],
    references: Sequence[np.ndarray],
    window: int | None = None,
    n_jobs: int = 1,
    stats: DTWStats | None = None,
) -> np.ndarray:
    """DTW distances between every query and every reference sequence.

    ``queries``: list of (T_i, d) arrays, ``references``: list of (T_j, d) arrays (same d).
    ``window``, ``n_jobs``, ``stats`` as in :func:`distance_matrix`.
    Returns (len(queries), len(references)) float64 distances in feature units.
    """
    q = pack(queries, what="query")
    r = pack(references, dim=q.dim if q.n else None, what="reference")
    return compute_pairs(q, r, symmetric=False, window=window, n_jobs=n_jobs, stats=stats)
