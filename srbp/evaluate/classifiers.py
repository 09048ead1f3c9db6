"""Classifiers on DTW distances, run fold by fold under the protocol of :mod:`.protocol`.

``svm_linear``
    Paper, Section 5: the representation of a sequence is its vector of DTW distances to the
    training sequences of the fold, standardised with the training mean/std per column (one
    block per matrix, blocks concatenated); one binary linear SVM per class (LIBSVM through
    scikit-learn: the solution of ``sklearn.svm.SVC(kernel="linear", C=C)``, see
    :class:`OneVsAllSVC`), one-vs-all; predicted class = highest decision value.
``nn1``
    1-nearest neighbour on the DTW distance to the training sequences; ties go to the
    smallest training sequence id. With several matrices the distance is
    ``sum_m D_m / sigma_m`` (``sigma_m`` = median training-training distance of matrix m).
    Decision value of class k = minus the distance to the nearest training sequence of k.
``svm_rbf_dtw``
    SVC on the precomputed kernel ``exp(-sum_m (D_m / sigma_m)^2)`` (one matrix:
    ``exp(-(d / sigma)^2)``), ``sigma_m = s * median`` of the off-diagonal training-training
    distances of matrix m, ``s`` a width multiplier from ``sigma_grid`` (default ``[1]``: the
    median itself); one-vs-all and argmax as for ``svm_linear``.

Argmax ties between classes go to the first class in sorted class order. ``C`` is either fixed
or chosen per outer fold by leave-one-training-fold-out inner cross-validation over a grid
(highest mean inner-fold accuracy; ties to the smallest C). For ``svm_rbf_dtw`` the width
multiplier ``s`` is chosen jointly with ``C`` by the same inner CV over ``sigma_grid x C_grid``
(each inner split's medians are those of its own training sequences); with a fixed C and a
grid of more than one ``s``, ``s`` alone is chosen by that inner CV. Ties in the inner score go
to ``s = 1`` first, then to the ``s`` nearest 1 by ratio (``|log s|``; of two, the larger, i.e.
the smoother kernel), and only then to the smallest C. Every ``s`` has its own prepared kernel,
so the SVMs reused along the ascending C grid (:meth:`OneVsAllSVC.fit` via
``Prepared.last_model``) never cross kernels.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from srbp.errors import ConfigError
from srbp.evaluate.binary_svm import BinarySVM, fit_binary
from srbp.evaluate.protocol import (
    AccuracySummary,
    DistanceScaler,
    Problem,
    Split,
    combined_distance,
    fold_splits,
    inner_splits,
    row_blocks,
    summarise_accuracy,
    training_widths,
)
from srbp.memory import release_free_memory

log = logging.getLogger(__name__)

#: Classifier names accepted by :func:`cross_validate`.
CLASSIFIERS: tuple[str, ...] = ("svm_linear", "nn1", "svm_rbf_dtw")
#: Classifiers that take a ``C``.
USES_C: frozenset[str] = frozenset({"svm_linear", "svm_rbf_dtw"})
#: Classifiers whose kernel width multiplier ``s`` is searched over ``sigma_grid``.
USES_SIGMA: frozenset[str] = frozenset({"svm_rbf_dtw"})


def check_sigma_grid(sigma_grid: Sequence[float] | None) -> list[float]:
    """The width multipliers, sorted and unique (``None`` -> ``[1.0]``); each must be > 0."""
    if sigma_grid is None:
        return [1.0]
    grid = sorted({float(s) for s in sigma_grid})
    if not grid:
        raise ConfigError("the sigma grid is empty; give at least one multiplier (e.g. 1)")
    bad = [s for s in grid if not (math.isfinite(s) and s > 0.0)]
    if bad:
        raise ConfigError(f"sigma grid multipliers must be finite and > 0, got {bad}")
    return grid


def sigma_tie_order(s: float) -> tuple[float, float]:
    """Sort key among equally scored multipliers: s = 1 first, then nearest 1 by ratio, then
    the larger (smoother kernel)."""
    return (abs(math.log(s)), -s)


class OneVsAllSVC:
    """One binary SVM per class (class k against the rest); predict = argmax decision.

    ``kernel`` is ``"linear"`` (``X`` = feature rows) or ``"precomputed"`` (``X`` = kernel
    rows against the training sequences). A class with no training example gets decision
    ``-inf``; a class holding every training example gets ``+inf``.

    The linear SVMs are fitted on their Gram matrix ``X X^T`` (LIBSVM's ``precomputed``
    kernel): the same optimisation problem and decision function as ``kernel="linear"``, with
    the dot products done once by BLAS instead of once per binary SVM (``tests/evaluate``
    checks the decision values against ``SVC(kernel="linear")``). Each binary SVM is fitted
    by :func:`srbp.evaluate.binary_svm.fit_binary`: LIBSVM through scikit-learn, the solution
    of ``SVC(kernel="precomputed", C=C)``, without ``SVC``'s per-call input validation.
    """

    def __init__(self, n_classes: int, kernel: str = "linear", C: float = 1.0) -> None:
        if kernel not in ("linear", "precomputed"):
            raise ValueError(f"kernel must be 'linear' or 'precomputed', not {kernel!r}")
        self.n_classes = n_classes
        self.kernel = kernel
        self.C = float(C)
        self.models: list[BinarySVM | float] = []
        self.reused = 0  # binary SVMs taken over from ``previous`` in the last fit
        self._Xtr: np.ndarray | None = None

    def _gram(self, X: np.ndarray) -> np.ndarray:
        if self.kernel == "precomputed":
            return np.ascontiguousarray(X, dtype=np.float64)
        assert self._Xtr is not None
        return np.ascontiguousarray(X @ self._Xtr.T)

    def fit(self, X: np.ndarray, y: np.ndarray, previous: OneVsAllSVC | None = None
            ) -> OneVsAllSVC:
        """Fit on ``X`` (n, d) or kernel (n, n) and class codes ``y`` (n,) in 0..K-1.

        ``previous``: a model fitted on the same ``X`` and ``y`` with a smaller or equal C.
        Its binary SVM of class k is kept when none of its dual coefficients reached its C
        (no bounded support vector): that solution satisfies the optimality (KKT) conditions
        of every larger C as well, so refitting would return the same decision function.
        This is what makes an ascending C grid cheap once the training data are separable.
        """
        self.models = []
        self.reused = 0
        self._Xtr = np.asarray(X, dtype=np.float64) if self.kernel == "linear" else None
        K = self._gram(X)
        keep = previous if previous is not None and previous.C <= self.C else None
        for k in range(self.n_classes):
            yk = (y == k).astype(np.int64)
            if yk.min() == yk.max():
                self.models.append(np.inf if yk[0] == 1 else -np.inf)
                continue
            old = keep.models[k] if keep is not None else None
            if isinstance(old, BinarySVM) and old.unbounded(keep.C):
                self.models.append(old)
                self.reused += 1
                continue
            self.models.append(fit_binary(K, yk, self.C))
        release_free_memory()  # the binary fits' kernel caches: freed, now returned
        return self

    def decision_function(self, X: np.ndarray) -> np.ndarray:
        """(n, K) float64 decision values; column k > 0 means "class k" for its binary SVM.

        Computed from each fitted SVM's support, dual coefficients and intercept
        (``K[:, support] @ dual_coef + intercept``, what ``SVC.decision_function`` returns for
        a binary precomputed-kernel SVM) with one kernel evaluation for all classes.
        """
        out = np.empty((X.shape[0], self.n_classes))
        fitted = [m for m in self.models if not isinstance(m, float)]
        K = self._gram(X) if fitted else None
        for k, m in enumerate(self.models):
            if isinstance(m, float):
                out[:, k] = m
            else:
                assert K is not None
                out[:, k] = m.decision(K)
        return out

    def predict(self, X: np.ndarray) -> np.ndarray:
        """(n,) int64 class codes: argmax of the decision values (first class on ties)."""
        return np.argmax(self.decision_function(X), axis=1)


@dataclass
class Prepared:
    """Inputs of one classifier for one split, computed from training statistics only.

    ``Xtr`` / ``Xte``: features (svm_linear), kernel rows (svm_rbf_dtw) or distances to the
    training sequences (nn1); ``Xte`` is ``None`` when ``make_test`` builds it on demand
    (:meth:`test_features`; ``svm_linear``, whose (n_test, M n_train) test rows are built
    after the fit, so they and the (n_train, n_train) Gram matrix are never held together).
    ``record``: every fitted statistic and the indices it saw.
    """

    name: str
    split: Split
    Xtr: np.ndarray
    Xte: np.ndarray | None
    record: dict[str, Any]
    #: the SVM fitted last on these inputs (reused along an ascending C grid, see
    #: :meth:`OneVsAllSVC.fit`); not part of the record
    last_model: OneVsAllSVC | None = field(default=None, repr=False)
    #: ``svm_linear``: the fitted standardiser (what a persisted model stores)
    scaler: DistanceScaler | None = field(default=None, repr=False)
    #: ``svm_rbf_dtw``: kernel widths sigma_m; ``nn1``: the widths of its combined distance
    widths: list[float] | None = field(default=None, repr=False)
    #: builds ``Xte`` when it is not kept (each call a new array)
    make_test: Callable[[], np.ndarray] | None = field(default=None, repr=False)
    #: ``svm_linear`` fitted at several C on these inputs (an inner CV's grid): its Gram
    #: matrices are computed once and kept (:meth:`train_gram`, :meth:`test_gram`), not
    #: once per C
    keep_kernels: bool = field(default=False, repr=False)
    _train_gram: np.ndarray | None = field(default=None, repr=False)
    _test_gram: np.ndarray | None = field(default=None, repr=False)

    def test_features(self) -> np.ndarray:
        """``Xte``, or a fresh one from ``make_test``."""
        if self.Xte is not None:
            return self.Xte
        assert self.make_test is not None
        return self.make_test()

    def train_gram(self) -> np.ndarray:
        """``svm_linear``'s kept (n_train, n_train) Gram matrix ``Xtr @ Xtr.T``, computed on
        first use by the product :class:`OneVsAllSVC` computes for ``kernel="linear"`` (so a
        fit on it gives the same bits): an inner CV fits every C of its grid on it."""
        if self._train_gram is None:
            self._train_gram = np.ascontiguousarray(self.Xtr @ self.Xtr.T)
        return self._train_gram

    def test_gram(self) -> np.ndarray:
        """``svm_linear``'s kept (n_test, n_train) test kernel ``Xte @ Xtr.T``, computed on
        first use (after the first fit, so the test rows, built for it and released, are
        never held with the training Gram's first computation)."""
        if self._test_gram is None:
            self._test_gram = np.ascontiguousarray(self.test_features() @ self.Xtr.T)
        return self._test_gram


def rbf_kernel(blocks: Sequence[np.ndarray], widths: Sequence[float]) -> np.ndarray:
    """``exp(-sum_m (D_m / w_m)^2)`` of distance blocks ``D_m`` (n, n_train), one per matrix.

    The one kernel of ``svm_rbf_dtw``: cross-validation (through :func:`rbf_kernel_rows`, on
    row blocks cut from the matrices) and persisted models (:mod:`srbp.query.model`) both
    call it, so their kernel values are the same numbers. Besides the result, one
    (n, n_train) temporary.
    """
    sq = np.zeros(blocks[0].shape)
    for D, w in zip(blocks, widths, strict=True):
        _add_square(sq, D, w)
    np.negative(sq, out=sq)
    return np.exp(sq, out=sq)


def _add_square(sq: np.ndarray, D: np.ndarray, w: float) -> None:
    """``sq += (D / w) ** 2`` with one temporary of ``D``'s shape (``x ** 2`` is ``x * x``)."""
    t = np.divide(D, w)
    np.multiply(t, t, out=t)
    sq += t


def rbf_kernel_rows(matrices: Sequence[np.ndarray], rows: np.ndarray, cols: np.ndarray,
                    widths: Sequence[float]) -> np.ndarray:
    """(len(rows), len(cols)) :func:`rbf_kernel` of the blocks ``D_m[rows][:, cols]``, computed
    by it row block by row block (:func:`srbp.evaluate.protocol.row_blocks`): besides the
    result, temporaries of one row block, never a whole (len(rows), len(cols)) block per
    matrix."""
    out = np.empty((len(rows), len(cols)))
    for b in row_blocks(len(rows)):
        out[b] = rbf_kernel([D[np.ix_(rows[b], cols)] for D in matrices], widths)
    return out


def nn1_decision(dist: np.ndarray, ytr: np.ndarray, n_classes: int
                 ) -> tuple[np.ndarray, np.ndarray]:
    """1-NN on distances ``dist`` (n, n_train) to training sequences of class codes ``ytr``.

    Returns ``(decision (n, K), predicted codes (n,))``: decision of class k = minus the
    distance to the nearest training sequence of k (``-inf`` when k has none); the prediction
    is the nearest training sequence's class, ties to the first training column (the smallest
    sequence id).
    """
    nearest = np.argmin(dist, axis=1)  # training indices are sorted by id: first = smallest
    pred = ytr[nearest]
    dec = np.full((dist.shape[0], n_classes), -np.inf)
    for k in range(n_classes):
        m = ytr == k
        if m.any():
            dec[:, k] = -dist[:, m].min(axis=1)
    return dec, pred


def prepare(name: str, matrices: Sequence[np.ndarray], split: Split,
            sigma_scale: float = 1.0) -> Prepared:
    """Representation of the training and test sequences of ``split`` for classifier ``name``.

    ``sigma_scale`` (``svm_rbf_dtw`` only): multiplier ``s`` of the median training distances,
    ``sigma_m = s * median_m``; a new ``s`` gives a new kernel, hence a new :class:`Prepared`.

    Memory (issue 22: at most two (N, N) float64 arrays per job, the matrices included): the
    blocks this needs, all cut from the matrices block by block (64 rows,
    :func:`srbp.evaluate.protocol.row_blocks`) straight into them: ``svm_linear``
    (n_train, M n_train) standardised training rows (test rows built after the fit, their
    Gram matrix (n_train, n_train) only during it, :meth:`OneVsAllSVC.fit`); ``svm_rbf_dtw``
    the (n_train, n_train) and (n_test, n_train) kernels; ``nn1`` the (n_test, n_train)
    distances; the medians one (n_train (n_train - 1) / 2,) vector at a time.
    """
    tr, te = split.train, split.test
    if name == "svm_linear":
        scaler = DistanceScaler.fit(matrices, tr)
        rec = {"scaler_fitted_on": scaler.fitted_on,
               "scaler_mean_of_means": [float(m.mean()) for m in scaler.means]}
        return Prepared(name, split, scaler.transform(matrices, tr), None, rec, scaler=scaler,
                        make_test=lambda: scaler.transform(matrices, te))
    if name == "svm_rbf_dtw":
        medians = training_widths(matrices, tr)
        widths = [float(sigma_scale) * m for m in medians]

        def kern(rows: np.ndarray) -> np.ndarray:
            return rbf_kernel_rows(matrices, rows, tr, widths)

        rec = {"sigma": widths, "sigma_scale": float(sigma_scale), "sigma_median": medians,
               "sigma_fitted_on": tr}
        return Prepared(name, split, kern(tr), kern(te), rec, widths=widths)
    if name == "nn1":
        widths = training_widths(matrices, tr) if len(matrices) > 1 else [1.0]
        rec = {"widths": widths, "widths_fitted_on": tr}
        return Prepared(name, split, np.empty((len(tr), 0)),
                        combined_distance(matrices, widths, te, tr), rec, widths=widths)
    raise ConfigError(f"unknown classifier {name!r}; choose from {', '.join(CLASSIFIERS)}")


def decide(prep: Prepared, codes: np.ndarray, n_classes: int, C: float | None
           ) -> tuple[np.ndarray, np.ndarray]:
    """Fit on the training rows and score the test rows.

    ``codes`` (N,) class codes of every sequence; only ``codes[split.train]`` is read.
    Returns ``(decision (n_test, K) float64, predicted codes (n_test,) int64)``.
    """
    ytr = codes[prep.split.train]
    if prep.name == "nn1":
        return nn1_decision(prep.test_features(), ytr, n_classes)
    C = 1.0 if C is None else C
    prep.record["svm_fitted_on"] = prep.split.train
    if prep.name == "svm_linear" and prep.keep_kernels:  # the kept Gram matrices
        kernel, train, test = "precomputed", prep.train_gram, prep.test_gram
    else:
        kernel = "linear" if prep.name == "svm_linear" else "precomputed"
        train, test = (lambda: prep.Xtr), prep.test_features
    model = OneVsAllSVC(n_classes, kernel=kernel, C=C)
    model.fit(train(), ytr, previous=prep.last_model)
    prep.last_model = model
    dec = model.decision_function(test())  # built after the fit (test_gram's docstring)
    return dec, np.argmax(dec, axis=1)


@dataclass
class FoldResult:
    """Outcome of one outer fold: test indices, predictions, decision values, C, records."""

    fold: int
    test: np.ndarray
    predicted: np.ndarray
    decision: np.ndarray
    C: float | None
    record: dict[str, Any] = field(default_factory=dict)
    #: the classifier's inputs and fitted model (``last_model``), for persisting it
    fitted: Prepared | None = field(default=None, repr=False, compare=False)


@dataclass
class CVResult:
    """Every outer fold of one classifier on one problem, and the accuracy summary."""

    classifier: str
    folds: list[FoldResult]
    summary: AccuracySummary
    parameters: dict[str, Any]

    def tested(self) -> np.ndarray:
        """Indices of all tested sequences, in fold order."""
        return np.concatenate([f.test for f in self.folds])


def best_of(scores: Mapping[tuple[float | None, float], float]) -> tuple[float | None, float]:
    """The ``(s, C)`` key of the highest score; ties to s = 1, then the s nearest 1 by ratio
    (the larger of two), then the smallest C (``s`` None: no width, ties to the smallest C)."""
    best = max(scores.values())
    return min((k for k, v in scores.items() if v == best),
               key=lambda k: ((0.0, 0.0) if k[0] is None else sigma_tie_order(k[0]), k[1]))


def select_params(name: str, problem: Problem, train: np.ndarray, grid: Sequence[float],
                  sigma_grid: Sequence[float] | None = None
                  ) -> tuple[float, float | None, dict[str, Any]]:
    """Choose C (and, for ``svm_rbf_dtw``, the width multiplier s) by leave-one-training-fold-out
    CV inside ``train`` (global indices).

    ``grid``: candidate C values (one value = a fixed C, only s is chosen); ``sigma_grid``:
    candidate s (default ``[1]``; ignored by classifiers without a kernel width). The pair with
    the highest mean inner-fold accuracy wins; ties go to s = 1, then the s nearest 1 by ratio
    (the larger of two), then the smallest C (:func:`sigma_tie_order`).

    Returns ``(C, s, record)``, ``s`` None for classifiers without a width. The record has
    ``scores`` (C -> mean inner-fold accuracy at the chosen s), ``per_fold`` (C -> {inner fold:
    accuracy} at the chosen s), ``inner`` (one entry per inner split and s: index sets and the
    fitted record); with a width also ``sigma_scale`` (the chosen s) and ``scores_by_sigma``
    (s -> C -> mean inner-fold accuracy).
    """
    if not grid:
        raise ConfigError("inner-CV C selection needs a non-empty --C-grid")
    codes = problem.label_codes()
    K = len(problem.classes)
    grid = sorted(float(c) for c in grid)
    sigmas: list[float | None] = (list(check_sigma_grid(sigma_grid)) if name in USES_SIGMA
                                  else [None])
    per_fold: dict[tuple[float | None, float], dict[int, float]] = {
        (s, c): {} for s in sigmas for c in grid}
    inner = []
    for sp in inner_splits(problem.folds, train):
        for s in sigmas:
            # a fresh Prepared per (inner split, s): its last_model only ever holds SVMs of
            # this kernel, reused along the ascending C grid
            prep = prepare(name, problem.matrices, sp, 1.0 if s is None else s)
            prep.keep_kernels = len(grid) > 1  # svm_linear: one Gram for every C
            entry: dict[str, Any] = {"fold": sp.fold, "train": sp.train, "test": sp.test,
                                     "record": prep.record}
            if s is not None:
                entry["sigma_scale"] = s
            inner.append(entry)
            for c in grid:
                _, pred = decide(prep, codes, K, c)
                per_fold[(s, c)][sp.fold] = float(np.mean(pred == codes[sp.test]))
            del prep  # its kernels go before the next (split, s) builds its own
            release_free_memory()
    scores = {k: float(np.mean(list(v.values()))) for k, v in per_fold.items()}
    s_best, c_best = best_of(scores)
    record: dict[str, Any] = {
        "scores": {c: scores[(s_best, c)] for c in grid},
        "per_fold": {c: per_fold[(s_best, c)] for c in grid},
        "inner": inner,
    }
    if s_best is not None:
        record["sigma_scale"] = s_best
        record["scores_by_sigma"] = {s: {c: scores[(s, c)] for c in grid} for s in sigmas}
    return c_best, s_best, record


def choose_params(name: str, problem: Problem, split: Split, C: float | None = 1.0,
                  C_grid: Sequence[float] | None = None, C_select: str = "fixed",
                  sigma_grid: Sequence[float] | None = None
                  ) -> tuple[float | None, float | None, dict[str, Any]]:
    """``(C, s, record)`` :func:`run_fold` fits ``split.train`` with: C (``None`` for nn1) and
    the width multiplier s chosen as its docstring says; ``record`` holds ``inner_cv`` when
    an inner CV chose them."""
    record: dict[str, Any] = {}
    sigmas = check_sigma_grid(sigma_grid)
    s: float | None = 1.0
    if name in USES_C and C_select == "inner_cv":
        C, s, record["inner_cv"] = select_params(name, problem, split.train, C_grid or [],
                                                 sigmas)
    elif name not in USES_C:
        C = None
    elif C_select != "fixed":
        raise ConfigError(f"C selection {C_select!r}: use 'fixed' or 'inner_cv'")
    elif name in USES_SIGMA and len(sigmas) > 1:
        _, s, record["inner_cv"] = select_params(name, problem, split.train,
                                                 [1.0 if C is None else C], sigmas)
    return C, s, record


def fit_fold(name: str, problem: Problem, split: Split, C: float | None, s: float | None,
             record: dict[str, Any]) -> FoldResult:
    """Fit classifier ``name`` on ``split.train`` at ``C`` and multiplier ``s`` (from
    :func:`choose_params`, whose ``record`` it extends) and predict ``split.test``."""
    prep = prepare(name, problem.matrices, split, 1.0 if s is None else s)
    dec, pred = decide(prep, problem.label_codes(), len(problem.classes), C)
    record.update(prep.record)
    return FoldResult(split.fold, split.test, pred, dec, C, record, fitted=prep)


def run_fold(name: str, problem: Problem, split: Split, C: float | None = 1.0,
             C_grid: Sequence[float] | None = None, C_select: str = "fixed",
             sigma_grid: Sequence[float] | None = None) -> FoldResult:
    """Fit classifier ``name`` on ``split.train`` and predict ``split.test``.

    ``sigma_grid`` (``svm_rbf_dtw``): width multipliers chosen by inner CV, jointly with C
    (``C_select="inner_cv"``) or alone at the fixed C when it holds more than one value.
    """
    C, s, record = choose_params(name, problem, split, C=C, C_grid=C_grid, C_select=C_select,
                                 sigma_grid=sigma_grid)
    return fit_fold(name, problem, split, C, s, record)


def check_fold_problems(problem: Problem, fold_problems: Mapping[int, Problem]) -> None:
    """Every outer fold has a problem over the same sequences, labels, groups and folds."""
    for sp in fold_splits(problem.folds):
        if sp.fold not in fold_problems:
            raise ConfigError(f"no per-fold distance matrices for outer fold {sp.fold}")
    for f, p in fold_problems.items():
        same = (p.ids == problem.ids and p.classes == problem.classes
                and np.array_equal(p.labels, problem.labels)
                and np.array_equal(p.folds, problem.folds)
                and np.array_equal(p.groups, problem.groups)
                and len(p.matrices) == len(problem.matrices))
        if not same:
            raise ConfigError(f"the problem of fold {f} differs from the others beyond distances")


def cross_validate(problem: Problem, name: str, C: float = 1.0,
                   C_grid: Sequence[float] | None = None, C_select: str = "fixed",
                   fold_problems: Mapping[int, Problem] | None = None,
                   sigma_grid: Sequence[float] | None = None) -> CVResult:
    """Run classifier ``name`` over every outer fold of ``problem`` (see module docstring).

    ``fold_problems`` (optional): outer fold -> the problem whose distances are used for that
    fold (every fit, the inner CV and the test distances), e.g. matrices whose per-frame block
    weights were fitted on that fold's training sequences; ``problem`` then only supplies ids,
    labels and folds (all must agree). ``sigma_grid``: see :func:`run_fold`.
    """
    if name not in CLASSIFIERS:
        raise ConfigError(f"unknown classifier {name!r}; choose from {', '.join(CLASSIFIERS)}")
    if fold_problems is not None:
        check_fold_problems(problem, fold_problems)
    results = []
    for sp in fold_splits(problem.folds, problem.ids):
        fold_problem = problem if fold_problems is None else fold_problems[sp.fold]
        fr = run_fold(name, fold_problem, sp, C=C, C_grid=C_grid, C_select=C_select,
                      sigma_grid=sigma_grid)
        fr.fitted = None  # the fold's features / kernels: only a persisted model needs them
        log.info("%s fold %d: C=%s%s accuracy %.4f (%d test)", name, sp.fold, fr.C,
                 f" s={fr.record['sigma_scale']:g}" if "sigma_scale" in fr.record else "",
                 float(np.mean(fr.predicted == problem.label_codes()[sp.test])), len(sp.test))
        results.append(fr)
    tested = np.concatenate([f.test for f in results])
    classes = np.array(problem.classes, dtype=object)
    pred = classes[np.concatenate([f.predicted for f in results])]
    folds = np.concatenate([np.full(len(f.test), f.fold) for f in results])
    summary = summarise_accuracy(folds, problem.labels[tested], pred)
    params: dict[str, Any] = {"classifier": name}
    if fold_problems is not None:
        params["distances"] = "per outer fold (fitted on that fold's training sequences)"
    if name in USES_C:
        params["C_select"] = C_select
        if C_select == "fixed":
            params["C"] = float(C)
        else:
            params["C_grid"] = sorted(float(c) for c in (C_grid or []))
    if name in USES_SIGMA:
        params["sigma_grid"] = check_sigma_grid(sigma_grid)
    return CVResult(name, results, summary, params)
