"""Honest model selection across evaluations: nested cross-validation from metrics files.

Each candidate is one (evaluation, classifier) whose metrics carry, per outer fold, the inner
cross-validation accuracies of its grid (C, and for ``svm_rbf_dtw`` the kernel width multiplier
s: ``inner_cv_mean_accuracy`` then holds the C scores at the chosen s, whose maximum is the
best of the whole grid; leave-one-training-fold-out on the four training folds; see
:mod:`srbp.evaluate.protocol`). For every outer fold the candidate with the best
inner score is chosen — the test fold never takes part in that choice — and its accuracy *on
that fold* is the selection's accuracy there. The mean over folds is therefore an unbiased
estimate of "pick the best pipeline configuration by cross-validation on the training data",
unlike the best row of a table, which is chosen by looking at the test folds.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from srbp.errors import ConfigError
from srbp.evaluate.metrics import read_metrics
from srbp.io.atomic import write_json_atomic
from srbp.io.paths import recorded

log = logging.getLogger(__name__)

#: name of the pseudo-classifier under which a selection is reported
SELECTED = "selected_by_inner_cv"


def candidates(metrics: Sequence[Mapping[str, Any]], classifiers: Sequence[str] | None = None
               ) -> list[tuple[str, str, Mapping]]:
    """``(evaluation, classifier, block)`` with inner-CV scores, sorted by name (tie order);
    only the ``classifiers`` named, when given."""
    out = []
    for m in metrics:
        for clf, block in m["classifiers"].items():
            if classifiers is not None and clf not in classifiers:
                continue
            if block.get("inner_cv_mean_accuracy"):
                out.append((m["representation"], clf, block))
    return sorted(out, key=lambda c: (c[0], c[1]))


def select(metrics: Sequence[Mapping[str, Any]], classifiers: Sequence[str] | None = None,
           name: str = "selected") -> dict[str, Any]:
    """Nested selection over the candidates of ``metrics`` (one dataset), restricted to the
    ``classifiers`` named when given (a pre-registered candidate set); ``name`` is the
    representation name of the result. With every candidate's people unordered, the result
    says so (``"people": "unordered"``, as the evaluations' metrics do).

    Returns a metrics dict in the layout of ``srbp evaluate`` (representation ``selected``, one
    classifier block :data:`SELECTED`) with, per fold, the chosen candidate and its inner score.
    Ties in the inner score go to the first candidate in name order.
    """
    datasets = {m["dataset"] for m in metrics}
    if len(datasets) != 1:
        raise ConfigError(f"selection needs the metrics of one dataset, got {sorted(datasets)}")
    cands = candidates(metrics, classifiers)
    if not cands:
        raise ConfigError("no candidate carries inner cross-validation scores")
    if classifiers is not None:
        found = {(rep, clf) for rep, clf, _ in cands}
        missing = [f"{m['representation']}/{c}" for m in metrics for c in classifiers
                   if (m["representation"], c) not in found]
        if missing:
            raise ConfigError(f"candidates without inner-CV scores: {', '.join(missing)}")
    folds = sorted(cands[0][2]["accuracy_per_fold"], key=int)
    acc, n_test, n_correct, choice, score, chosen = {}, {}, {}, {}, {}, {}
    for f in folds:
        best = None
        for rep, clf, block in cands:
            inner = block["inner_cv_mean_accuracy"].get(f)
            if not inner:
                raise ConfigError(f"{rep}/{clf}: no inner-CV scores for fold {f}")
            s = max(inner.values())
            if best is None or s > best[0]:
                best = (s, rep, clf, block)
        s, rep, clf, block = best
        choice[f] = f"{rep}/{clf}"
        score[f] = s
        acc[f] = block["accuracy_per_fold"][f]
        n_test[f] = block["n_test_per_fold"][f]
        n_correct[f] = block["n_correct_per_fold"][f]
        chosen[f] = {k: block[f"{k}_per_fold"][f] for k in ("C", "sigma_scale")
                     if f in block.get(f"{k}_per_fold", {})}
    values = np.array([acc[f] for f in folds])
    first = metrics[0]
    return {
        "representation": name,
        "dataset": next(iter(datasets)),
        "n_sequences": first.get("n_sequences"),
        "n_tested": sum(n_test.values()),
        "classes": first.get("classes"),
        "classifiers": {
            SELECTED: {
                "accuracy_per_fold": acc,
                "n_test_per_fold": n_test,
                "n_correct_per_fold": n_correct,
                "accuracy_mean_of_folds": float(values.mean()),
                "accuracy_std_of_folds": float(values.std()),
                "accuracy_pooled": sum(n_correct.values()) / sum(n_test.values()),
                "choice_per_fold": choice,
                "inner_score_per_fold": score,
                "chosen_parameters_per_fold": chosen,
                "parameters": {"C_select": "inner_cv", "selection": "nested, inner CV"},
            }
        },
        "parameters": dict(first.get("parameters") or {}),
        "candidates": [f"{rep}/{clf}" for rep, clf, _ in cands],
        **({"people": "unordered"} if all(m.get("people") == "unordered" for m in metrics)
           else {}),
        "retrieval": {},
    }


def select_files(paths: Sequence[str | Path], out: str | Path,
                 classifiers: Sequence[str] | None = None, name: str = "selected"
                 ) -> dict[str, Any]:
    """:func:`select` over the metrics files ``paths``, written to ``out`` with the files'
    paths (``metrics_files``, relative to the results folder: :mod:`srbp.io.paths`); logs the
    choice of every fold. Returns what it wrote."""
    result = select(read_metrics(paths), classifiers, name)
    result["metrics_files"] = recorded(paths, [out])
    write_json_atomic(result, out)
    block = result["classifiers"][SELECTED]
    for fold, choice in block["choice_per_fold"].items():
        log.info("fold %s: %s (inner %.4f) -> test %.4f", fold, choice,
                 block["inner_score_per_fold"][fold], block["accuracy_per_fold"][fold])
    log.info("selected by inner CV: mean of folds %.4f over %d candidates",
             block["accuracy_mean_of_folds"], len(result["candidates"]))
    return result
