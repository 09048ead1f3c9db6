"""Evaluation: cross-subject classification (SVM, 1-NN) and retrieval on DTW distances.

:mod:`.protocol` (fold splits, training-only statistics, accuracy summaries),
:mod:`.classifiers` (``svm_linear``, ``nn1``, ``svm_rbf_dtw``), :mod:`.retrieval`
(mAP, P@k), :mod:`.inputs` (stored matrices, left-out sequences, per-fold matrix folders),
:mod:`.evaluation` (running evaluations), :mod:`.outputs` (the metrics and predictions files),
:mod:`.metrics` (reading metrics files back), :mod:`.selection` (nested selection across
evaluations); :mod:`.command` and :mod:`.select_command` parse the options of ``srbp
evaluate`` and ``srbp select``.

The names below are resolved on first use, so that ``srbp select`` (which needs no
classifier) does not load scikit-learn.
"""

from __future__ import annotations

from srbp._lazy import lazy_exports

_LAZY = {
    "CLASSIFIERS": "srbp.evaluate.classifiers",
    "cross_validate": "srbp.evaluate.classifiers",
    "Problem": "srbp.evaluate.protocol",
    "fold_splits": "srbp.evaluate.protocol",
    "make_problem": "srbp.evaluate.protocol",
    "evaluate_retrieval": "srbp.evaluate.retrieval",
}

__getattr__, __all__ = lazy_exports("srbp.evaluate", _LAZY)
