"""Similarity matrices of Figure 3: representative poses and whole sequences.

Similarity of two items at distance ``d`` is ``exp(-d^2 / m^2)`` with ``m`` the median of the
off-diagonal distances (``i < j``) of the matrix; items are ordered by class, then sequence id.
The summary number is the ratio of the mean within-class similarity to the mean between-class
similarity, both over off-diagonal pairs only (the diagonal, always 1, is left out).

The images show each row on its own scale, the per-row rank (:func:`row_rank`): in row i, the
sequence most similar to i is 1 and the least similar 0, so that every class's block is
visible however far apart the classes are (one global bandwidth, the median, makes the
closest class, hugging in SRBP, saturate black and the rest white). The ratios are computed on
the similarities, not on the ranks. An image of more than :data:`IMAGE_ITEMS_MAX` items shows
the mean rank of cells of consecutive items of one class (:func:`image_edges`).

Memory: Figure 3 is computed from its one (N, N) distance matrix :data:`ROW_BLOCK` rows at a
time (:func:`similarity_image`); the similarity and rank matrices, the class-ordered matrix
and the masks of the ratios are never held whole, and every number is the one of the
whole-matrix formulas (the means summed as numpy sums a whole array, :class:`PairwiseSum`).

Representative pose of a sequence (``pose_choice``):

``middle``
    the temporal middle frame: among the frames whose features are all finite, the one at
    position ``(n - 1) // 2`` in frame order.
``max_total``
    the frame whose sum of the selected feature columns is largest (for SRBP inter features:
    the frame of strongest interaction); ties go to the earliest frame. Non-finite frames are
    skipped.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from srbp.datasets.classes import SBU_CLASSES
from srbp.dtw.people import representation_permutations
from srbp.errors import InputError
from srbp.evaluate import protocol

log = logging.getLogger(__name__)

POSE_CHOICES: tuple[str, ...] = ("middle", "max_total")


def class_order(labels: Sequence[str]) -> list[str]:
    """Class names in SBU release order when they are all SBU classes, else sorted."""
    present = set(map(str, labels))
    if present <= set(SBU_CLASSES):
        return [c for c in SBU_CLASSES if c in present]
    return sorted(present)


def order_by_class(ids: Sequence[str], labels: Sequence[str]) -> np.ndarray:
    """Positions sorting items by (class in :func:`class_order`, sequence id)."""
    rank = {c: i for i, c in enumerate(class_order(labels))}
    keys = [(rank[str(lab)], str(s)) for s, lab in zip(ids, labels, strict=True)]
    return np.array(sorted(range(len(keys)), key=keys.__getitem__), dtype=np.int64)


#: Rows of a similarity matrix computed at a time: every step of Figure 3 beyond its one
#: N x N distance matrix holds O(ROW_BLOCK * N) values, besides one vector of the N (N - 1) / 2
#: off-diagonal distances for the median.
ROW_BLOCK = 32
#: rows of a Gram-matrix panel of :func:`unordered_pose_distances`
GRAM_ROWS = 1024

#: Values summed at a time by :class:`PairwiseSum` (numpy's pairwise summation above it).
PAIRWISE_LEAF = 1 << 16


def median_offdiagonal(D: np.ndarray, positions: np.ndarray | None = None) -> float:
    """Median of the off-diagonal (``i < j``) entries of ``D[np.ix_(p, p)]`` (``p``:
    ``positions``, default all rows of the square ``D``); 1.0 when there is none or it is not
    positive: :func:`srbp.evaluate.protocol.median_offdiagonal` (one vector of the
    ``n (n - 1) / 2`` values, no copy of the submatrix)."""
    p = np.arange(D.shape[0]) if positions is None else np.asarray(positions, dtype=np.int64)
    return protocol.median_offdiagonal(D, p)


def median_scale(D: np.ndarray) -> float:
    """Median off-diagonal (``i < j``) entry of ``D`` (1.0 when there is none or it is 0)."""
    return median_offdiagonal(D)


def _to_similarity(block: np.ndarray, scale: float) -> np.ndarray:
    """``exp(-(block / scale) ** 2)`` in place (the same operations, value for value, as on
    the whole matrix); ``block``, C-contiguous float64, returned."""
    np.divide(block, scale, out=block)
    np.square(block, out=block)
    np.negative(block, out=block)
    np.exp(block, out=block)
    return block


def similarity_from_distances(D: np.ndarray) -> np.ndarray:
    """(N, N) similarity ``exp(-D^2 / median^2)`` of a symmetric distance matrix ``D``
    (one new (N, N) array besides ``D``)."""
    D = np.asarray(D, dtype=np.float64)
    return _to_similarity(D.copy(), median_scale(D))


def similarity_rows(D: np.ndarray, positions: np.ndarray, scale: float, start: int,
                    stop: int) -> np.ndarray:
    """Rows ``start:stop`` of the similarity matrix ``exp(-(D[np.ix_(p, p)] / scale) ** 2)``
    (``p``: ``positions``), shape ``(stop - start, len(p))``, without the (N, N) submatrix."""
    return _to_similarity(D[np.ix_(positions[start:stop], positions)], scale)


class PairwiseSum:
    """Sum of a float64 sequence of known length ``n`` fed in order (:meth:`add`), bit for bit
    ``np.add.reduce`` of the whole sequence at once, holding :data:`PAIRWISE_LEAF` values.

    numpy sums a contiguous float64 array pairwise: a range of more than 128 values is split
    at ``h - h % 8`` (``h`` = half its length) and the two sums added. The same splits are
    made here down to ranges of at most ``leaf`` values, each summed by numpy (which splits
    it as it would inside the whole), and the sums are added back up the same tree.
    """

    def __init__(self, n: int, leaf: int = PAIRWISE_LEAF) -> None:
        if leaf < 128:
            raise ValueError("leaf: at least 128 values (numpy's own block)")
        self.n = int(n)
        self._leaf = leaf
        self._sizes = self._leaf_sizes(self.n)
        self._buf = np.empty(max(self._sizes, default=0))
        self._k = 0
        self._fill = 0
        self._sums: list[np.float64] = []

    def _leaf_sizes(self, n: int) -> list[int]:
        if n <= self._leaf:
            return [n]
        h = n // 2
        h -= h % 8
        return self._leaf_sizes(h) + self._leaf_sizes(n - h)

    def add(self, values: np.ndarray) -> None:
        """Append ``values`` (1-D) to the sequence."""
        pos, total = 0, len(values)
        while pos < total:
            if self._k >= len(self._sizes):
                raise ValueError(f"more than the {self.n} values announced")
            size = self._sizes[self._k]
            take = min(size - self._fill, total - pos)
            self._buf[self._fill:self._fill + take] = values[pos:pos + take]
            self._fill += take
            pos += take
            if self._fill == size:
                self._sums.append(np.add.reduce(self._buf[:size]))
                self._k += 1
                self._fill = 0

    def total(self) -> np.float64:
        """The sum (0.0 for an empty sequence); every announced value must have been added."""
        if self.n == 0:
            return np.float64(0.0)
        if self._k != len(self._sizes):
            raise ValueError(f"{self.n} values announced, fewer added")
        sums = iter(self._sums)

        def up(n: int) -> np.float64:
            if n <= self._leaf:
                return next(sums)
            h = n // 2
            h -= h % 8
            left = up(h)
            return left + up(n - h)

        return up(self.n)


#: Colour-bar label of the Figure 3 images.
ROW_RANK_LABEL = "rank within the row (1 = most similar to the row's item, 0 = least)"


def _rank_rows(block: np.ndarray, start: int) -> np.ndarray:
    """Rows ``start : start + len(block)`` of :func:`row_rank` of a similarity matrix whose
    rows these are: ``block`` (B, N) -> (B, N)."""
    from scipy.stats import rankdata

    b, n = block.shape
    R = np.ones((b, n))
    if n < 3:
        return R
    off = np.ones((b, n), dtype=bool)
    off[np.arange(b), start + np.arange(b)] = False
    vals = block[off].reshape(b, n - 1)
    R[off] = ((rankdata(vals, axis=1) - 1.0) / (n - 2)).ravel()
    return R


def row_rank(S: np.ndarray) -> np.ndarray:
    """(N, N) per-row rank of a similarity matrix, scaled to 0..1; the diagonal is 1.

    ``R[i, j]`` = (rank of ``S[i, j]`` among row i's off-diagonal entries, ties averaged, 0 for
    the least similar) / (N - 2). Rows are ranked separately, so ``R`` is not symmetric; it
    depends only on the order of distances within each row (not on any bandwidth). Ranked
    :data:`ROW_BLOCK` rows at a time.
    """
    S = np.asarray(S, dtype=np.float64)
    n = S.shape[0]
    R = np.ones((n, n))
    for a in range(0, n, ROW_BLOCK):
        R[a:a + ROW_BLOCK] = _rank_rows(S[a:a + ROW_BLOCK], a)
    return R


def euclidean_distances(X: np.ndarray) -> np.ndarray:
    """(N, N) Euclidean distances between the rows of ``X`` (N, d).

    ``sqrt(max(|x_i|^2 + |x_j|^2 - 2 x_i . x_j, 0))``, the diagonal 0: the Gram matrix
    ``X @ X.T`` is turned into the distances in place, :data:`ROW_BLOCK` rows at a time, so
    one (N, N) array is held (plus O(ROW_BLOCK * N)).
    """
    sq = np.sum(X * X, axis=1)
    d2 = X @ X.T
    for a in range(0, len(sq), ROW_BLOCK):
        _gram_to_squared(d2[a:a + ROW_BLOCK], sq, a)
    np.maximum(d2, 0.0, out=d2)
    np.fill_diagonal(d2, 0.0)
    return np.sqrt(d2, out=d2)


def _gram_to_squared(gram: np.ndarray, sq: np.ndarray, start: int) -> np.ndarray:
    """Rows ``start:`` of ``sq[:, None] + sq[None, :] - 2.0 * G`` from the rows ``gram`` of
    ``G``, which are overwritten with them (and returned)."""
    np.multiply(gram, 2.0, out=gram)
    d2 = sq[start:start + len(gram), None] + sq[None, :]
    return np.subtract(d2, gram, out=gram)


def unordered_pose_distances(X: np.ndarray, columns: Sequence[str]) -> np.ndarray:
    """(N, N) Euclidean distances between poses ``X`` (N, d) with the people unordered: the
    minimum over the permutations of the second pose's people, the columns permuted as
    :func:`srbp.dtw.people.representation_permutations` derives from ``columns``.

    One (N, N) array is held, the running minimum, with one panel of :data:`GRAM_ROWS` rows
    of a permutation's Gram matrix ``X @ X[:, p].T`` at a time (turned into squared
    distances in place, :data:`ROW_BLOCK` rows at a time); the minimum with the transpose is
    taken tile by tile. Up to :data:`GRAM_ROWS` poses the panel is the whole Gram matrix.
    """
    perms, _, _ = representation_permutations([list(columns)])
    sq = np.sum(X * X, axis=1)
    n = len(sq)
    best = np.empty((n, n))
    for a in range(0, n, GRAM_ROWS):
        panel = X[a:a + GRAM_ROWS]
        out = best[a:a + GRAM_ROWS]
        for k, p in enumerate(perms):
            gram = panel @ X[:, p].T
            for b in range(0, len(gram), ROW_BLOCK):
                _gram_to_squared(gram[b:b + ROW_BLOCK], sq, a + b)
            if k == 0:
                out[...] = gram
            else:
                np.minimum(out, gram, out=out)
            del gram
    np.maximum(best, 0.0, out=best)
    np.fill_diagonal(best, 0.0)
    _symmetric_minimum(best)
    return np.sqrt(best, out=best)


def _symmetric_minimum(A: np.ndarray, tile: int = 256) -> None:
    """``A = np.minimum(A, A.T)`` in place, tile by tile (each entry the same operation,
    ``minimum(A[i, j], A[j, i])`` in that order)."""
    n = A.shape[0]
    for a in range(0, n, tile):
        for b in range(a, n, tile):
            upper = A[a:a + tile, b:b + tile].copy()
            lower = A[b:b + tile, a:a + tile].copy()
            A[a:a + tile, b:b + tile] = np.minimum(upper, lower.T)
            if b != a:
                A[b:b + tile, a:a + tile] = np.minimum(lower, upper.T)


@dataclass(frozen=True)
class BlockRatio:
    """Mean within-class and between-class off-diagonal similarity, and their ratio."""

    mean_within: float
    mean_between: float
    ratio: float


class _RatioSums:
    """The sums of :func:`within_between_ratio`, fed row blocks of the similarity matrix: the
    within-class off-diagonal values and the between-class values in row-major order (the
    order of ``S[mask]``), summed as numpy sums them (:class:`PairwiseSum`)."""

    def __init__(self, labels: Sequence[object]) -> None:
        codes: dict[object, int] = {}
        self.codes = np.array([codes.setdefault(x, len(codes)) for x in labels],
                              dtype=np.int64)
        counts = np.bincount(self.codes, minlength=len(codes)).astype(np.int64)
        n = len(self.codes)
        self.within = PairwiseSum(int(np.sum(counts * (counts - 1))))
        self.between = PairwiseSum(n * n - int(np.sum(counts * counts)))

    def add(self, block: np.ndarray, start: int) -> None:
        """Rows ``start : start + len(block)`` of the similarity matrix."""
        b = len(block)
        same = self.codes[start:start + b, None] == self.codes[None, :]
        self.between.add(block[~same])
        same[np.arange(b), start + np.arange(b)] = False
        self.within.add(block[same])

    def result(self) -> BlockRatio:
        nw, nb = self.within.n, self.between.n
        mw = float(self.within.total() / nw) if nw else float("nan")
        mb = float(self.between.total() / nb) if nb else float("nan")
        ratio = mw / mb if nb and mb > 0 else float("nan")
        return BlockRatio(mw, mb, ratio)


def within_between_ratio(S: np.ndarray, labels: Sequence[str]) -> BlockRatio:
    """Ratio of the mean within-class to the mean between-class similarity (off-diagonal).

    The means are those of ``S[same & off].mean()`` and ``S[~same].mean()`` to the last bit,
    summed :data:`ROW_BLOCK` rows at a time (no (N, N) mask or selection).
    """
    sums = _RatioSums(labels)
    for a in range(0, S.shape[0], ROW_BLOCK):
        sums.add(S[a:a + ROW_BLOCK], a)
    return sums.result()


#: Figure 3 images of more items than this are drawn from block means (:func:`image_edges`);
#: the axes are about 590 pixels wide, so up to here every item is at least one pixel.
IMAGE_ITEMS_MAX = 500


def image_edges(labels_in_order: Sequence[str], max_cells: int = IMAGE_ITEMS_MAX
                ) -> np.ndarray | None:
    """Cell boundaries of a Figure 3 image of more than ``max_cells`` items (None up to
    ``max_cells``: every item is its own cell).

    Each class's run of items (``labels_in_order`` is ordered by class) is cut into
    ``ceil(run / g)`` cells of consecutive items as equal as possible, ``g = ceil(N /
    max_cells)``, so that no cell straddles two classes and there are at most
    ``max_cells`` + (number of classes) cells a side. Returns the (M + 1,) item positions
    ``0 = e_0 < ... < e_M = N``; cell ``k`` holds items ``e_k .. e_{k+1} - 1``.
    """
    lab = list(map(str, labels_in_order))
    n = len(lab)
    if n <= max_cells:
        return None
    g = -(-n // max_cells)
    edges = [0]
    start = 0
    for i in range(1, n + 1):
        if i == n or lab[i] != lab[start]:
            run = i - start
            k = -(-run // g)
            sizes = [run // k + (1 if c < run % k else 0) for c in range(k)]
            for s in sizes:
                edges.append(edges[-1] + s)
            start = i
    return np.array(edges, dtype=np.int64)


@dataclass(frozen=True)
class SimilarityImage:
    """Figure 3's numbers for one matrix: its ratios and the image drawn.

    ``ratio``: :func:`within_between_ratio` of the similarity matrix; ``image``: (M, M) in
    0..1, the per-row ranks (:func:`row_rank`) when ``edges`` is None (M = N), else the mean
    rank of each cell (rows ``edges[k]:edges[k+1]``, columns ``edges[l]:edges[l+1]``; the
    diagonal's 1s included); ``edges``: (M + 1,) item boundaries of the cells, or None.
    """

    ratio: BlockRatio
    image: np.ndarray
    edges: np.ndarray | None


def similarity_image(D: np.ndarray, labels_in_order: Sequence[str], positions: np.ndarray,
                     scale: float, edges: np.ndarray | None = None) -> SimilarityImage:
    """Ratios and image of the similarity matrix ``S = exp(-(D[np.ix_(p, p)] / scale) ** 2)``
    (``p``: ``positions``, the items in class order; ``labels_in_order``: their labels) in one
    pass over row blocks of ``S``, never held whole.

    The same numbers as :func:`within_between_ratio` and :func:`row_rank` of ``S``; with
    ``edges`` (:func:`image_edges`) the image is the (M, M) cell means of the ranks instead of
    the (N, N) ranks. Memory beyond ``D``: the image and O(:data:`ROW_BLOCK` * N).
    """
    p = np.asarray(positions, dtype=np.int64)
    n = len(p)
    sums = _RatioSums(labels_in_order)
    if edges is None:
        image = np.ones((n, n))
        blocks = [(a, min(a + ROW_BLOCK, n)) for a in range(0, n, ROW_BLOCK)]
    else:
        edges = np.asarray(edges, dtype=np.int64)
        sizes = np.diff(edges)
        image = np.zeros((len(sizes), len(sizes)))
        blocks, first = [], 0
        for k in range(1, len(edges)):  # whole cells, about ROW_BLOCK rows a block
            if edges[k] - edges[first] >= ROW_BLOCK or k == len(edges) - 1:
                blocks.append((first, k))
                first = k
    for lo, hi in blocks:
        a, b = (lo, hi) if edges is None else (int(edges[lo]), int(edges[hi]))
        S = similarity_rows(D, p, scale, a, b)
        sums.add(S, a)
        R = _rank_rows(S, a)
        del S
        if edges is None:
            image[a:b] = R
            continue
        cols = np.add.reduceat(R, edges[:-1], axis=1)
        cells = np.add.reduceat(cols, edges[lo:hi] - a, axis=0)
        image[lo:hi] = cells / (sizes[lo:hi, None] * sizes[None, :])
    return SimilarityImage(sums.result(), image, edges)


def representative_poses(
    path: str | Path,
    choice: str = "middle",
    column_pattern: str | None = None,
) -> tuple[list[str], np.ndarray, list[str]]:
    """One pose per sequence from a feature Parquet file.

    The file has ``sequence_id``, ``frame`` and float64 feature columns (rows of a sequence
    contiguous, ordered by frame). ``column_pattern`` (regex, ``re.search``) selects the
    columns used (default: all features). Returns ``(ids, X (n, d) float64, columns)``;
    sequences without a finite frame are dropped (logged).
    """
    if choice not in POSE_CHOICES:
        raise InputError(f"pose choice {choice!r}: one of {POSE_CHOICES}")
    schema = pq.read_schema(path)
    feats = [n for n in schema.names if n not in ("sequence_id", "frame")]
    if column_pattern:
        feats = [n for n in feats if re.search(column_pattern, n)]
    if not feats:
        raise InputError(f"{path}: no feature columns match {column_pattern!r}")
    table = pq.read_table(path, columns=["sequence_id", *feats])
    sid = table.column("sequence_id").to_numpy(zero_copy_only=False).astype(str)
    X = np.column_stack([table.column(n).to_numpy(zero_copy_only=False).astype(np.float64)
                         for n in feats])
    starts = np.flatnonzero(np.r_[True, sid[1:] != sid[:-1]])
    ends = np.r_[starts[1:], len(sid)]
    ids, poses = [], []
    for s, e in zip(starts, ends, strict=True):
        block = X[s:e]
        ok = np.flatnonzero(np.all(np.isfinite(block), axis=1))
        if len(ok) == 0:
            log.warning("%s: sequence %s has no finite frame; left out", path, sid[s])
            continue
        if choice == "middle":
            pick = ok[(len(ok) - 1) // 2]
        else:
            pick = ok[int(np.argmax(block[ok].sum(axis=1)))]
        ids.append(str(sid[s]))
        poses.append(block[pick])
    if len(set(ids)) != len(ids):
        raise InputError(f"{path}: rows of a sequence are not contiguous")
    return ids, np.vstack(poses), feats
