"""Evaluation: cross-subject classification (SVM, 1-NN) and retrieval on DTW distances.

:mod:`.protocol` (fold splits, training-only statistics, accuracy summaries),
:mod:`.classifiers` (``svm_linear``, ``nn1``, ``svm_rbf_dtw``), :mod:`.retrieval`
(mAP, P@k) and :mod:`.command` (the ``srbp evaluate`` subcommand).
"""

from srbp.evaluate.classifiers import CLASSIFIERS, cross_validate
from srbp.evaluate.protocol import Problem, fold_splits, make_problem
from srbp.evaluate.retrieval import evaluate_retrieval

__all__ = [
    "CLASSIFIERS",
    "Problem",
    "cross_validate",
    "evaluate_retrieval",
    "fold_splits",
    "make_problem",
]
