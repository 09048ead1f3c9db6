"""Similarity matrices of Figure 3: representative poses and whole sequences.

Similarity of two items at distance ``d`` is ``exp(-d^2 / m^2)`` with ``m`` the median of the
off-diagonal distances (``i < j``) of the matrix; items are ordered by class, then sequence id.
The summary number is the ratio of the mean within-class similarity to the mean between-class
similarity, both over off-diagonal pairs only (the diagonal, always 1, is left out).

The images show each row on its own scale, the per-row rank (:func:`row_rank`): in row i, the
sequence most similar to i is 1 and the least similar 0, so that every class's block is
visible however far apart the classes are (one global bandwidth, the median, makes the
closest class, hugging in SRBP, saturate black and the rest white). The ratios are computed on
the similarities, not on the ranks.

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


def median_scale(D: np.ndarray) -> float:
    """Median off-diagonal (``i < j``) entry of ``D`` (1.0 when there is none or it is 0)."""
    iu = np.triu_indices(D.shape[0], k=1)
    if len(iu[0]) == 0:
        return 1.0
    m = float(np.median(D[iu]))
    return m if m > 0 else 1.0


def similarity_from_distances(D: np.ndarray) -> np.ndarray:
    """(N, N) similarity ``exp(-D^2 / median^2)`` of a symmetric distance matrix ``D``."""
    D = np.asarray(D, dtype=np.float64)
    return np.exp(-(D / median_scale(D)) ** 2)


#: Colour-bar label of the Figure 3 images.
ROW_RANK_LABEL = "rank within the row (1 = most similar to the row's item, 0 = least)"


def row_rank(S: np.ndarray) -> np.ndarray:
    """(N, N) per-row rank of a similarity matrix, scaled to 0..1; the diagonal is 1.

    ``R[i, j]`` = (rank of ``S[i, j]`` among row i's off-diagonal entries, ties averaged, 0 for
    the least similar) / (N - 2). Rows are ranked separately, so ``R`` is not symmetric; it
    depends only on the order of distances within each row (not on any bandwidth).
    """
    from scipy.stats import rankdata

    S = np.asarray(S, dtype=np.float64)
    n = S.shape[0]
    R = np.ones((n, n))
    if n < 3:
        return R
    off = ~np.eye(n, dtype=bool)
    vals = S[off].reshape(n, n - 1)
    R[off] = ((rankdata(vals, axis=1) - 1.0) / (n - 2)).ravel()
    return R


def euclidean_distances(X: np.ndarray) -> np.ndarray:
    """(N, N) Euclidean distances between the rows of ``X`` (N, d)."""
    sq = np.sum(X * X, axis=1)
    d2 = sq[:, None] + sq[None, :] - 2.0 * (X @ X.T)
    np.maximum(d2, 0.0, out=d2)
    np.fill_diagonal(d2, 0.0)
    return np.sqrt(d2)


def unordered_pose_distances(X: np.ndarray, columns: Sequence[str]) -> np.ndarray:
    """(N, N) Euclidean distances between poses ``X`` (N, d) with the people unordered: the
    minimum over the permutations of the second pose's people, the columns permuted as
    :func:`srbp.dtw.people.representation_permutations` derives from ``columns``."""
    perms, _, _ = representation_permutations([list(columns)])
    sq = np.sum(X * X, axis=1)
    best = None
    for p in perms:
        d2 = sq[:, None] + sq[None, :] - 2.0 * (X @ X[:, p].T)
        best = d2 if best is None else np.minimum(best, d2)
    np.maximum(best, 0.0, out=best)
    np.fill_diagonal(best, 0.0)
    return np.sqrt(np.minimum(best, best.T))


@dataclass(frozen=True)
class BlockRatio:
    """Mean within-class and between-class off-diagonal similarity, and their ratio."""

    mean_within: float
    mean_between: float
    ratio: float


def within_between_ratio(S: np.ndarray, labels: Sequence[str]) -> BlockRatio:
    """Ratio of the mean within-class to the mean between-class similarity (off-diagonal)."""
    lab = np.asarray(labels, dtype=object)
    same = lab[:, None] == lab[None, :]
    off = ~np.eye(len(lab), dtype=bool)
    w = S[same & off]
    b = S[~same]
    mw = float(w.mean()) if w.size else float("nan")
    mb = float(b.mean()) if b.size else float("nan")
    ratio = mw / mb if b.size and mb > 0 else float("nan")
    return BlockRatio(mw, mb, ratio)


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
