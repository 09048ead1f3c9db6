"""Retrieval on DTW distances: mean average precision and precision at k.

Each sequence queries every sequence of the *other* capture groups (never its own group, so
never itself) — under a train/test protocol (:mod:`srbp.folds`), each sequence of the test
part queries the training part; candidates are ranked by distance ascending, equal distances
by sequence id ascending; a candidate is relevant when it has the query's label. No labels or
folds are used to build the ranking. With several matrices the distance is
``sum_m D_m / median_m`` where ``median_m`` is the median off-diagonal distance of matrix m
over all sequences (a label-free rescaling, so no matrix dominates by its units).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from srbp.errors import InputError
from srbp.evaluate.protocol import Problem, median_offdiagonal
from srbp.folds import TEST_FOLD, is_train_test

#: Default cut-offs of precision at k.
DEFAULT_KS: tuple[int, ...] = (1, 5, 10)


def average_precision(relevant: Sequence[bool]) -> float:
    """AP of one ranked list: mean over the relevant ranks r of (relevant in top r) / r.

    ``relevant`` (n,) bool in rank order. NaN when nothing is relevant.
    """
    rel = np.asarray(relevant, dtype=bool)
    if not rel.any():
        return float("nan")
    hits = np.cumsum(rel)
    ranks = np.arange(1, len(rel) + 1)
    return float(np.mean(hits[rel] / ranks[rel]))


def precision_at_k(relevant: Sequence[bool], k: int) -> float:
    """Relevant fraction of the top ``k`` (divided by ``k`` even when fewer are ranked)."""
    if k < 1:
        raise InputError(f"retrieval cut-off k must be >= 1, got {k}")
    rel = np.asarray(relevant, dtype=bool)
    return float(rel[:k].sum() / k)


def rank_candidates(dist: np.ndarray, cand_ids: Sequence[str]) -> np.ndarray:
    """Order of candidates: distance ascending, then id ascending. Returns positions."""
    return np.lexsort((np.asarray(cand_ids, dtype=object).astype(str), dist))


@dataclass(frozen=True)
class RetrievalResult:
    """Per-query table and the means over queries that have at least one relevant candidate."""

    per_query: pd.DataFrame
    mean_ap: float
    precision: dict[int, float]
    n_queries: int
    n_without_relevant: int

    @classmethod
    def from_table(cls, table: pd.DataFrame, ks: Sequence[int]) -> RetrievalResult:
        """Summarise a per-query table (``n_relevant, ap, p@<k>`` columns): means over the
        queries with at least one relevant candidate."""
        ok = table["n_relevant"] > 0

        def mean(col: str) -> float:
            return float(table.loc[ok, col].mean()) if ok.any() else float("nan")

        return cls(
            per_query=table,
            mean_ap=mean("ap"),
            precision={k: mean(f"p@{k}") for k in ks},
            n_queries=int(ok.sum()),
            n_without_relevant=int((~ok).sum()),
        )

    def as_dict(self) -> dict:
        """JSON-ready summary: ``mAP``, ``P@k``, counts and the rules used."""
        out = {"mAP": self.mean_ap}
        out.update({f"P@{k}": v for k, v in self.precision.items()})
        out.update({
            "n_queries": self.n_queries,
            "n_queries_without_relevant": self.n_without_relevant,
            "candidates": "all sequences of other capture groups",
            "ranking": "distance ascending, ties by sequence id",
            "relevant": "same label",
        })
        return out


class RetrievalRows:
    """The distances retrieval ranks by, one query row at a time: ``rows[q]`` is (N,) float64,
    row ``q`` of the matrix itself, or of the sum of the matrices each divided by its median
    off-diagonal distance; the (N, N) sum is never built (only the medians and one row)."""

    def __init__(self, matrices: Sequence[np.ndarray]) -> None:
        self.matrices = list(matrices)
        everyone = np.arange(self.matrices[0].shape[0])
        self.medians = ([] if len(self.matrices) == 1
                        else [median_offdiagonal(D, everyone) for D in self.matrices])

    def __getitem__(self, q: int) -> np.ndarray:
        if len(self.matrices) == 1:
            return self.matrices[0][q]
        return sum(D[q] / med for D, med in zip(self.matrices, self.medians, strict=True))


def evaluate_retrieval(problem: Problem, ks: Sequence[int] = DEFAULT_KS) -> RetrievalResult:
    """Retrieval over every sequence of ``problem`` (all folds, also those without a fold);
    under a train/test protocol (:mod:`srbp.folds`), each sequence of the test part queries
    the training part. Memory: the matrices, one (N,) row per query and, with several
    matrices, one (N (N - 1) / 2,) vector while each median is taken."""
    D = RetrievalRows(problem.matrices)
    ids = np.array(problem.ids, dtype=object)
    groups = problem.groups
    queries = range(problem.n)
    if is_train_test(problem.folds):  # the test part queries the training part
        queries = np.flatnonzero(problem.folds == TEST_FOLD)
        training = np.flatnonzero(problem.folds > TEST_FOLD)
    rows = []
    for q in queries:
        if is_train_test(problem.folds):
            cand = training
        else:
            # a sequence without a group ("") only excludes itself
            same = (groups == groups[q]) if groups[q] != "" else (np.arange(problem.n) == q)
            same[q] = True
            cand = np.flatnonzero(~same)
        order = cand[rank_candidates(D[q][cand], ids[cand])]
        rel = problem.labels[order] == problem.labels[q]
        row = {"sequence_id": ids[q], "label": problem.labels[q], "group": groups[q],
               "n_candidates": len(order), "n_relevant": int(rel.sum()),
               "ap": average_precision(rel),
               "top1": ids[order[0]] if len(order) else None}
        row.update({f"p@{k}": precision_at_k(rel, k) for k in ks})
        rows.append(row)
    return RetrievalResult.from_table(pd.DataFrame(rows), ks)
