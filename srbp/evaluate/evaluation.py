"""Running evaluations: the classifiers and the retrieval of one representation, and the
evaluations of one ``srbp evaluate`` call, each writing its two files (:mod:`.outputs`).

One evaluation (:class:`Target`) joins one or more DTW matrices into one representation
(in distance space), or takes its distances per outer fold from the folders of
``srbp dtw-folds`` (test fold ``f``: every fitted statistic, the inner CV, the test distances
and the retrieval queries of fold ``f`` use ``DIR/fold<f>/`` only). The options shared by the
evaluations of one call are :class:`Options`; :data:`STUDY_PROTOCOL` is the study's.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from srbp.evaluate.classifiers import CVResult, check_sigma_grid, cross_validate
from srbp.evaluate.inputs import (
    drop_excluded,
    excluded_sequences,
    fold_matrix_dirs,
    matrices_people,
    read_matrix,
)
from srbp.evaluate.metrics import METRICS_KIND
from srbp.evaluate.outputs import classifier_metrics, fold_weights, write_outputs
from srbp.evaluate.protocol import NO_FOLD, Problem, make_problem
from srbp.evaluate.retrieval import DEFAULT_KS, RetrievalResult, evaluate_retrieval
from srbp.folds import TEST_FOLD, is_train_test
from srbp.io.paths import recorded, recorded_one

log = logging.getLogger(__name__)

#: The defaults of ``srbp evaluate``: the study's protocol, equal to the ``evaluation:`` block
#: of the shipped ``config/config.yaml`` (tested), so that an evaluation run by hand gives the
#: workflow's figures.
STUDY_PROTOCOL: dict[str, Any] = {
    "classifiers": ["svm_linear", "nn1", "svm_rbf_dtw"],
    "C_grid": [0.01, 0.1, 1.0, 10.0, 100.0],
    "sigma_grid": [0.5, 1.0, 2.0],
}

#: ``path -> (ids, D)`` of a stored matrix (:func:`srbp.evaluate.inputs.read_matrix`)
MatrixReader = Callable[[str | Path], tuple[list[str], np.ndarray]]


def retrieval_per_fold(fold_problems: Mapping[int, Problem], ks: Sequence[int] = DEFAULT_KS
                       ) -> RetrievalResult:
    """Retrieval where a query of fold ``f`` is ranked with the distances of fold ``f``.

    Queries without a fold use the smallest fold's distances. Candidates and relevance are
    those of :func:`~srbp.evaluate.retrieval.evaluate_retrieval`.
    """
    folds = sorted(fold_problems)
    first = fold_problems[folds[0]]
    fold_of = dict(zip(first.ids, first.folds.tolist(), strict=True))
    parts = []
    for f in folds:
        table = evaluate_retrieval(fold_problems[f], ks=ks).per_query
        mine = table["sequence_id"].map(fold_of)
        keep = (mine == f) | ((mine == NO_FOLD) & (f == folds[0]))
        parts.append(table[keep.to_numpy()])
    table = pd.concat(parts).sort_values("sequence_id", kind="stable").reset_index(drop=True)
    return RetrievalResult.from_table(table, ks)


def evaluate(problem: Problem, representation: str, classifiers: Sequence[str],
             C: float = 1.0, C_grid: Sequence[float] | None = None, C_select: str = "fixed",
             ks: Sequence[int] = DEFAULT_KS,
             fold_problems: Mapping[int, Problem] | None = None,
             sigma_grid: Sequence[float] | None = None,
             ) -> tuple[list[CVResult], dict[str, Any]]:
    """Run every classifier and the retrieval; return results and the metrics dictionary.

    With ``fold_problems`` (outer fold -> problem), test fold ``f`` is classified with the
    distances of ``fold_problems[f]`` only, and its queries are ranked with them.
    ``sigma_grid``: the ``svm_rbf_dtw`` width multipliers (default ``[1]``).
    """
    t0 = time.perf_counter()
    sigma_grid = check_sigma_grid(sigma_grid)
    results = [cross_validate(problem, c, C=C, C_grid=C_grid, C_select=C_select,
                              fold_problems=fold_problems, sigma_grid=sigma_grid)
               for c in classifiers]
    if fold_problems is None:
        retrieval = evaluate_retrieval(problem, ks=ks)
    else:
        retrieval = retrieval_per_fold(fold_problems, ks=ks)
    no_fold = [problem.ids[i] for i in np.flatnonzero(problem.folds == NO_FOLD)]
    metrics: dict[str, Any] = {
        "kind": METRICS_KIND,
        "representation": representation,
        "dataset": problem.dataset,
        "classes": list(problem.classes),
        "n_sequences": problem.n,
        "n_tested": int(np.sum(problem.folds == TEST_FOLD) if is_train_test(problem.folds)
                        else np.sum(problem.folds != NO_FOLD)),
        "sequences_without_fold": no_fold,
        "parameters": _parameters(classifiers, C, C_grid, C_select, sigma_grid, ks,
                                  fold_problems is not None, len(problem.matrices)),
        "classifiers": {r.classifier: classifier_metrics(r) for r in results},
        "retrieval": retrieval.as_dict(),
    }
    log.info("%s: evaluated in %.2f s", representation, time.perf_counter() - t0)
    return results, metrics


def _parameters(classifiers: Sequence[str], C: float, C_grid: Sequence[float] | None,
                C_select: str, sigma_grid: Sequence[float], ks: Sequence[int], per_fold: bool,
                n_matrices: int) -> dict[str, Any]:
    """The ``parameters`` block of the metrics: the options and what each classifier does."""
    return {
        "classifiers": list(classifiers),
        "C_select": C_select,
        "C": float(C) if C_select == "fixed" else None,
        "C_grid": sorted(float(c) for c in C_grid) if C_grid else None,
        "sigma_grid": sigma_grid,
        "n_matrices": n_matrices,
        "folds": "given per sequence; test fold f, train = other folds; null fold: unused",
        "accuracy_mean": "mean of per-fold accuracies (accuracy_pooled: all folds pooled)",
        "svm_linear": "distances to training sequences, train mean/std standardised per "
                      "matrix, concatenated; one-vs-all linear SVC (LIBSVM, fitted on the "
                      "Gram matrix X X^T: the same problem as kernel='linear'); argmax",
        "svm_rbf_dtw": "SVC on exp(-sum_m (d_m/sigma_m)^2), sigma_m = s x median "
                       "off-diagonal training-training distance, s from sigma_grid chosen "
                       "with C by the same inner CV (fixed C: s alone if the grid has "
                       "several values; ties: s = 1, then s nearest 1 by ratio, the larger "
                       "of two, then the smallest C); one-vs-all; argmax",
        "nn1": "1-NN on sum_m d_m/sigma_m (single matrix: raw d); ties by sequence id",
        "retrieval_ks": list(ks),
        "distances": "one set of matrices per outer fold (test fold f: every fit, the "
                     "inner CV, the test distances and fold f's retrieval queries use "
                     "fold f's matrices)" if per_fold else "shared",
    }


@dataclass(frozen=True)
class Options:
    """The options shared by the evaluations of one ``srbp evaluate`` call.

    ``index``: the dataset index Parquet file; ``C_select``: ``fixed`` (``C``) or
    ``inner_cv`` (over ``C_grid``); ``sigma_grid``: the ``svm_rbf_dtw`` width multipliers;
    ``ks``: retrieval cut-offs; ``step`` (metres) and ``tags``: recorded in every metrics file
    (a target's own step and tags take precedence).
    """

    index: str
    classifiers: Sequence[str]
    C: float
    C_grid: Sequence[float] | None
    C_select: str
    sigma_grid: Sequence[float] | None
    ks: Sequence[int] = DEFAULT_KS
    step: float | None = None
    tags: tuple[tuple[str, Any], ...] = ()


@dataclass(frozen=True)
class Target:
    """One evaluation: a representation's matrices and the two files it writes."""

    name: str
    matrix: tuple[str, ...]
    fold_matrices: str | None
    out_predictions: str
    out_metrics: str
    #: this evaluation's step and tags (over the shared ones of :class:`Options`)
    step: float | None = None
    tags: tuple[tuple[str, Any], ...] = ()


def run_targets(options: Options, targets: Sequence[Target]) -> None:
    """Evaluate every target, in order, each output written atomically; a matrix that several
    targets use is read once (and kept read-only, so no evaluation changes what the next one
    reads), and released after the last target that uses it: at any time the job holds the
    matrices of the current target plus those a later target will use again."""
    index = pq.read_table(options.index).to_pandas()
    matrices: dict[str, tuple[list[str], np.ndarray]] = {}
    uses: dict[str, int] = {}
    for t in targets:
        for p in t.matrix:
            uses[str(p)] = uses.get(str(p), 0) + 1

    def read_once(path: str | Path) -> tuple[list[str], np.ndarray]:
        if str(path) not in uses:  # not a shared matrix (a per-fold folder): not kept
            return read_matrix(path)
        if str(path) not in matrices:
            ids, D = read_matrix(path)
            D.flags.writeable = False
            matrices[str(path)] = (ids, D)
        return matrices[str(path)]

    for t in targets:
        run_target(options, index, t, read_once)
        for p in t.matrix:
            uses[str(p)] -= 1
            if uses[str(p)] == 0:
                matrices.pop(str(p), None)


def run_target(options: Options, index: pd.DataFrame, t: Target,
               read: MatrixReader = read_matrix) -> None:
    """Evaluate one target with the shared ``options``; write its two files.

    ``read``: ``path -> (ids, D)`` (:func:`~srbp.evaluate.inputs.read_matrix`, or a reader
    that keeps what it read). Sequences of the index that a matrix left out (recorded in its
    manifest with the reason, e.g. no valid frame) are left out of the evaluation and named in
    the metrics (``excluded_sequences``); any other sequence a matrix lacks is an error.
    """
    index_ids = {str(s) for s in index["sequence_id"]}
    mats = [read(p) for p in t.matrix]
    fold_dirs = fold_matrix_dirs(t.fold_matrices, index) if t.fold_matrices else {}
    excluded = excluded_sequences([*t.matrix, *fold_dirs.values()])
    index = drop_excluded(index, excluded, t.name)
    fold_problems = None
    matrices = [str(p) for p in t.matrix]
    if t.fold_matrices:
        fold_problems = {f: make_problem(index, [read(d), *mats]) for f, d in fold_dirs.items()}
        problem = fold_problems[min(fold_problems)]
        matrices = [str(Path(t.fold_matrices) / "fold{f}"), *matrices]
    else:
        problem = make_problem(index, mats)
    results, metrics = evaluate(problem, t.name, options.classifiers, C=options.C,
                                C_grid=options.C_grid, C_select=options.C_select,
                                ks=options.ks, fold_problems=fold_problems,
                                sigma_grid=options.sigma_grid)
    metrics["excluded_sequences"] = {sid: why for sid, why in excluded.items()
                                     if sid in index_ids}
    _record_inputs(metrics, options, t, matrices, [*t.matrix, *fold_dirs.values()])
    write_outputs(problem, t.name, results, metrics, options.classifiers, options.C_select,
                  t.out_predictions, t.out_metrics)
    for name, block in metrics["classifiers"].items():
        log.info("%s %s: mean of folds %.4f, pooled %.4f", t.name, name,
                 block["accuracy_mean_of_folds"], block["accuracy_pooled"])
    log.info("%s retrieval: mAP %.4f", t.name, metrics["retrieval"]["mAP"])


def _record_inputs(metrics: dict[str, Any], options: Options, t: Target, matrices: list[str],
                   matrix_dirs: Sequence[str | Path]) -> None:
    """Add to ``metrics`` what the evaluation read (paths relative to the results folder),
    the people protocol of its matrices, its step and tags."""
    outs = [t.out_metrics, t.out_predictions]
    metrics["paths"] = ("relative to the results folder (the folder holding the index, the "
                        "matrices and this file)")
    metrics["index"] = recorded_one(options.index, outs)
    metrics["matrices"] = recorded(matrices, outs)
    if t.fold_matrices:
        metrics["fold_matrices"] = recorded_one(t.fold_matrices, outs)
        weights = fold_weights(t.fold_matrices)
        if weights is not None:
            metrics["fold_weights"] = weights
    people = matrices_people(matrix_dirs)
    if people != "ordered":
        metrics["people"] = people
    metrics["step"] = t.step if t.step is not None else options.step
    metrics["tags"] = {**dict(options.tags), **dict(t.tags)}
