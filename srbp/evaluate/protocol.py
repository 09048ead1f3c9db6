"""The cross-validation protocol: aligned inputs, fold splits and training-only statistics.

Everything here works on an in-memory :class:`Problem`: the dataset index (labels, capture
groups, folds) aligned with one or more symmetric DTW distance matrices over the same
sequences. Rows and columns are ordered by ``sequence_id``, so "the first of equals" is always
"the smallest sequence id" (deterministic tie breaking).

Leakage rule: every statistic fitted for test fold ``f`` (standardisation means and standard
deviations, RBF kernel widths, the SVM itself, the inner-CV choice of ``C``) is computed from
rows of the training sequences only, and from distances among training sequences only. Each
fitted object records the sequence indices it saw (``fitted_on``) so tests can check it.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from srbp.errors import ConfigError
from srbp.folds import NO_FOLD, TEST_FOLD, outer_folds
from srbp.io import scratch

log = logging.getLogger(__name__)



@dataclass(frozen=True)
class Problem:
    """Index and distance matrices aligned on one order of sequences (sorted by id).

    ``ids`` (N,) sequence ids; ``labels`` (N,) class names (str); ``groups`` (N,) capture
    groups (str, ``""`` when unknown); ``folds`` (N,) int64 fold 1..k, :data:`TEST_FOLD` (the
    test part of a train/test protocol) or :data:`NO_FOLD` (see :mod:`srbp.folds`);
    ``matrices`` M arrays (N, N) float64 DTW distances (same units as the features' DTW);
    ``classes`` sorted class names (the column order of every decision matrix);
    ``dataset`` the index's dataset name.
    """

    ids: tuple[str, ...]
    labels: np.ndarray
    groups: np.ndarray
    folds: np.ndarray
    matrices: tuple[np.ndarray, ...]
    classes: tuple[str, ...]
    dataset: str = ""

    @property
    def n(self) -> int:
        """Number of sequences N."""
        return len(self.ids)

    def label_codes(self) -> np.ndarray:
        """(N,) int64 position of each label in :attr:`classes`."""
        lookup = {c: i for i, c in enumerate(self.classes)}
        return np.array([lookup[lab] for lab in self.labels], dtype=np.int64)


@dataclass(frozen=True)
class Split:
    """One train/test split: ``train`` and ``test`` are sorted int64 indices into a Problem."""

    fold: int
    train: np.ndarray
    test: np.ndarray


#: rows of one block of the blockwise passes over an (N, N) matrix: a block of N columns is
#: 64 / N of the matrix (at N = 5,000, 2.6 MB against 200 MB)
BLOCK_ROWS = 64


def row_blocks(n_rows: int) -> list[slice]:
    """Slices of ``range(n_rows)`` of :data:`BLOCK_ROWS` rows (the last one shorter): the row
    blocks of the blockwise passes, a fixed fraction of an (N, N) matrix (strictly smaller
    than it for N > BLOCK_ROWS)."""
    return [slice(a, min(n_rows, a + BLOCK_ROWS)) for a in range(0, n_rows, BLOCK_ROWS)]


def align_matrix(ids: Sequence[str], D: np.ndarray, order: Sequence[str]) -> np.ndarray:
    """``D`` (n, n) over ``ids`` re-ordered to ``order`` (every id of ``order`` must be there).

    Raises :class:`ConfigError` when the matrix misses sequences, is not square, not finite
    or not symmetric (relative tolerance 1e-9).

    Memory: when ``ids`` already is ``order`` (the usual case, both sorted) the result is a
    read-only view of ``D`` (no copy); otherwise one (len(order), len(order)) copy. The checks
    run row block by row block (:func:`row_blocks`), so their temporaries are
    (:data:`BLOCK_ROWS`, N) blocks, never (N, N).
    """
    D = np.asarray(D, dtype=np.float64)
    if D.ndim != 2 or D.shape[0] != D.shape[1] or D.shape[0] != len(ids):
        raise ConfigError(f"distance matrix of shape {D.shape} for {len(ids)} ids")
    pos = {s: i for i, s in enumerate(ids)}
    missing = [s for s in order if s not in pos]
    if missing:
        raise ConfigError(
            f"distance matrix lacks {len(missing)} sequences of the index, e.g. {missing[:3]}"
        )
    take = np.array([pos[s] for s in order], dtype=np.int64)
    if len(take) == D.shape[0] and np.array_equal(take, np.arange(len(take))):
        out = D.view()
        out.flags.writeable = False
    else:
        out = D[np.ix_(take, take)]
    n = out.shape[0]
    blocks = row_blocks(n)
    if not all(np.all(np.isfinite(out[b])) for b in blocks):
        raise ConfigError("distance matrix has non-finite entries")
    # np.allclose(out, out.T) is np.all(np.isclose(...)): the same test, block by block
    if not all(np.all(np.isclose(out[b], out[:, b].T, rtol=1e-9, atol=0.0)) for b in blocks):
        raise ConfigError("distance matrix is not symmetric")
    return out


def make_problem(
    index: pd.DataFrame,
    matrices: Sequence[tuple[Sequence[str], np.ndarray]],
) -> Problem:
    """Build a :class:`Problem` from the dataset index and ``(ids, D)`` matrices.

    ``index`` needs ``sequence_id, label, group, fold`` (``dataset`` optional); null folds
    become :data:`NO_FOLD`. Matrix ids not in the index are dropped (logged).
    """
    need = {"sequence_id", "label", "group", "fold"}
    if not need <= set(index.columns):
        raise ConfigError(f"index lacks columns {sorted(need - set(index.columns))}")
    if not matrices:
        raise ConfigError("no distance matrix given")
    idx = index.sort_values("sequence_id", kind="stable").reset_index(drop=True)
    if idx["sequence_id"].duplicated().any():
        raise ConfigError("index has duplicate sequence ids")
    order = [str(s) for s in idx["sequence_id"]]
    aligned = []
    for ids, D in matrices:
        extra = set(map(str, ids)) - set(order)
        if extra:
            log.info("matrix has %d sequences not in the index; dropped", len(extra))
        aligned.append(align_matrix([str(s) for s in ids], D, order))
    folds = idx["fold"].astype("Int64").fillna(NO_FOLD).to_numpy(dtype=np.int64)
    datasets = sorted({str(d) for d in idx["dataset"].dropna()}) if "dataset" in idx else []
    labels = idx["label"].astype(str).to_numpy(dtype=object)
    return Problem(
        ids=tuple(order),
        labels=labels,
        groups=idx["group"].fillna("").astype(str).to_numpy(dtype=object),
        folds=folds,
        matrices=tuple(aligned),
        classes=tuple(sorted(set(labels))),
        dataset="+".join(datasets),
    )


def fold_splits(folds: np.ndarray, ids: Sequence[str] | None = None) -> list[Split]:
    """Outer splits (:mod:`srbp.folds`): for each fold ``f`` (ascending), test = fold ``f``,
    train = the other folds; with a test part (:data:`~srbp.folds.TEST_FOLD`), one split,
    test = the test part, train = every numbered fold.

    Sequences with :data:`NO_FOLD` are in neither set (logged when there are any).
    """
    folds = np.asarray(folds, dtype=np.int64)
    unfolded = np.flatnonzero(folds == NO_FOLD)
    if len(unfolded):
        named = [ids[i] for i in unfolded[:5]] if ids is not None else list(unfolded[:5])
        log.warning(
            "%d sequences have no fold: never tested, not used for training (e.g. %s)",
            len(unfolded), named,
        )
    values = outer_folds(folds.tolist())
    if values == [TEST_FOLD]:
        if not np.any(folds > TEST_FOLD):
            raise ConfigError("a train/test protocol needs a training part (folds >= 1)")
    elif len(values) < 2:
        raise ConfigError(f"cross-validation needs at least 2 folds, found {values}")
    return [
        Split(
            fold=f,
            train=np.flatnonzero((folds != f) & (folds != NO_FOLD)),
            test=np.flatnonzero(folds == f),
        )
        for f in values
    ]


def inner_splits(folds: np.ndarray, train: np.ndarray) -> list[Split]:
    """Leave-one-training-fold-out splits of ``train`` (indices stay global).

    Only the folds of the ``train`` sequences are looked at; raises when fewer than 2.
    """
    train = np.asarray(train, dtype=np.int64)
    tf = np.asarray(folds, dtype=np.int64)[train]
    values = sorted(set(tf.tolist()))
    if len(values) < 2:
        raise ConfigError(f"inner cross-validation needs at least 2 training folds, got {values}")
    return [Split(fold=g, train=train[tf != g], test=train[tf == g]) for g in values]


@dataclass
class DistanceScaler:
    """Standardiser of distance-space representations, fitted on training sequences.

    The representation of sequence ``i`` is, per matrix ``m``, the row ``D_m[i, train]``
    (distances to the training sequences); each column is standardised with the mean and
    standard deviation (``ddof=0``) over the training rows; zero-std columns get std 1. The
    per-matrix blocks are concatenated: ``(n_rows, M * n_train)``.
    """

    train: np.ndarray
    means: list[np.ndarray] = field(default_factory=list)
    stds: list[np.ndarray] = field(default_factory=list)

    @property
    def fitted_on(self) -> np.ndarray:
        """Sequence indices whose distances the statistics were computed from (= train)."""
        return self.train

    @classmethod
    def fit(cls, matrices: Sequence[np.ndarray], train: np.ndarray) -> DistanceScaler:
        """Fit on the training-by-training blocks ``D_m[train][:, train]`` only."""
        train = np.asarray(train, dtype=np.int64)
        scaler = cls(train=train)
        for D in matrices:
            mean, std = _column_mean_std(D, train)
            std[std == 0.0] = 1.0
            scaler.means.append(mean)
            scaler.stds.append(std)
        return scaler

    def transform(self, matrices: Sequence[np.ndarray], rows: np.ndarray) -> np.ndarray:
        """(len(rows), M * n_train) standardised distances of ``rows`` to the training set.

        Filled row block by row block into the preallocated result, which lives in a
        memory-mapped scratch file when large (:func:`srbp.io.scratch.empty`): besides it,
        one (block rows, n_train) temporary (:func:`row_blocks`).
        """
        rows = np.asarray(rows, dtype=np.int64)
        nt = len(self.train)
        out = scratch.empty((len(rows), len(matrices) * nt))
        for m, (D, mu, sd) in enumerate(zip(matrices, self.means, self.stds, strict=True)):
            for b in row_blocks(len(rows)):
                blk = D[np.ix_(rows[b], self.train)]
                np.subtract(blk, mu, out=blk)
                np.divide(blk, sd, out=out[b, m * nt:(m + 1) * nt])
        return out


def _column_mean_std(D: np.ndarray, train: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n_train,) means and standard deviations (``ddof=0``) of the columns of
    ``D[train][:, train]``: ``block.mean(axis=0)`` and ``block.std(axis=0)`` computed on
    column blocks of at least two columns (a reduction over axis 0 adds the rows in order
    whatever the number of columns, so the numbers are those of the whole block), each block
    (n_train, BLOCK_ROWS) instead of (n_train, n_train) plus std's temporary of the same
    size."""
    n = len(train)
    mean = np.empty(n)
    std = np.empty(n)
    step = BLOCK_ROWS
    starts = list(range(0, n, step))
    if len(starts) > 1 and n - starts[-1] < 2:  # no one-column block (pairwise summation)
        starts.pop()
    for i, a in enumerate(starts):
        z = starts[i + 1] if i + 1 < len(starts) else n
        block = D[np.ix_(train, train[a:z])]
        mean[a:z] = block.mean(axis=0)
        std[a:z] = block.std(axis=0)
    return mean, std


def median_offdiagonal(D: np.ndarray, rows: np.ndarray) -> float:
    """Median of ``D[rows][:, rows]`` over the off-diagonal pairs ``i < j`` (1.0 if none or 0).

    The pairs are copied row by row into one preallocated (n (n - 1) / 2,) vector, in the
    order ``block[np.triu_indices(n, 1)]`` gives, whose median is taken in place: no
    (n, n) block and no index arrays.
    """
    rows = np.asarray(rows, dtype=np.int64)
    n = len(rows)
    if n < 2:
        return 1.0
    vec = np.empty(n * (n - 1) // 2)
    at = 0
    for i in range(n - 1):
        vec[at:at + n - 1 - i] = D[rows[i], rows[i + 1:]]
        at += n - 1 - i
    med = float(np.median(vec, overwrite_input=True))
    return med if med > 0.0 else 1.0


def training_widths(matrices: Sequence[np.ndarray], train: np.ndarray) -> list[float]:
    """Per matrix, the median training-training distance (kernel width sigma, distance units)."""
    return [median_offdiagonal(D, train) for D in matrices]


def combined_distance(
    matrices: Sequence[np.ndarray], widths: Sequence[float], rows: np.ndarray, cols: np.ndarray
) -> np.ndarray:
    """(len(rows), len(cols)) sum over matrices of ``D_m / width_m`` (one matrix: ``D / w``);
    besides the result, one row block temporary (:func:`row_blocks`)."""
    rows = np.asarray(rows, dtype=np.int64)
    cols = np.asarray(cols, dtype=np.int64)
    out = np.zeros((len(rows), len(cols)))
    for D, w in zip(matrices, widths, strict=True):
        for b in row_blocks(len(rows)):
            blk = D[np.ix_(rows[b], cols)]
            np.divide(blk, w, out=blk)
            out[b] += blk
    return out


@dataclass(frozen=True)
class AccuracySummary:
    """Per-fold accuracies (fraction 0..1), their mean (the headline), std and pooled accuracy.

    ``pooled`` = all correct / all tested, over the union of the test folds.
    """

    per_fold: dict[int, float]
    n_test: dict[int, int]
    n_correct: dict[int, int]
    mean_of_folds: float
    std_of_folds: float
    pooled: float


def accuracy(true: Sequence, pred: Sequence) -> float:
    """Fraction of equal entries (NaN for empty input)."""
    t = np.asarray(true, dtype=object)
    p = np.asarray(pred, dtype=object)
    if t.shape != p.shape:
        raise ValueError(f"true {t.shape} and predicted {p.shape} differ in shape")
    return float(np.mean(t == p)) if len(t) else float("nan")


def summarise_accuracy(folds: Sequence[int], true: Sequence, pred: Sequence) -> AccuracySummary:
    """Accuracy per fold, mean of per-fold accuracies, their std (ddof=0), pooled accuracy."""
    f = np.asarray(folds, dtype=np.int64)
    t = np.asarray(true, dtype=object)
    p = np.asarray(pred, dtype=object)
    per, n_test, n_ok = {}, {}, {}
    for g in sorted(set(f.tolist())):
        m = f == g
        n_test[g] = int(m.sum())
        n_ok[g] = int((t[m] == p[m]).sum())
        per[g] = n_ok[g] / n_test[g]
    vals = np.array(list(per.values()))
    return AccuracySummary(
        per_fold=per,
        n_test=n_test,
        n_correct=n_ok,
        mean_of_folds=float(vals.mean()) if len(vals) else float("nan"),
        std_of_folds=float(vals.std()) if len(vals) else float("nan"),
        pooled=accuracy(t, p),
    )
