"""The two files of one evaluation: the metrics JSON and the predictions Parquet file.

``metrics.json`` (``"kind"``: :data:`~srbp.evaluate.metrics.METRICS_KIND`), per classifier
(:func:`classifier_metrics`): per-fold accuracy, mean of per-fold accuracies, pooled accuracy,
C per fold, for ``svm_rbf_dtw`` the kernel widths and the width multiplier s per fold, the
inner-CV scores; then the retrieval's mAP and P@k, every parameter, the inputs (paths relative
to the results folder), the sequences left out. Accuracies are fractions in 0..1;
non-finite values are ``null`` (:func:`srbp.io.atomic.write_json_atomic`). The key ``people``
is present only for matrices with people unordered (``"people": "unordered"``); its absence
means people in file order.

The predictions file: one row per tested sequence and classifier (:data:`PREDICTION_DOCS`),
plus one decision column per class.

Reading metrics files back: :func:`srbp.evaluate.metrics.read_metrics`.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from srbp.evaluate.classifiers import USES_C, USES_SIGMA, CVResult
from srbp.evaluate.protocol import Problem
from srbp.io.atomic import write_json_atomic
from srbp.io.parquet import with_metadata, write_atomic

PREDICTION_DOCS: dict[str, str] = {
    "sequence_id": "tested sequence",
    "dataset": "dataset name",
    "fold": "outer fold the sequence was tested in (1..k)",
    "representation": "representation name (one or more DTW matrices joined)",
    "classifier": "svm_linear | nn1 | svm_rbf_dtw",
    "C": "SVM C used for this fold (null for nn1)",
    "true_label": "class of the sequence",
    "predicted_label": "predicted class",
}


def predictions_table(problem: Problem, representation: str, results: Sequence[CVResult]
                      ) -> pa.Table:
    """Arrow table of every tested sequence for every classifier (see PREDICTION_DOCS)."""
    classes = np.array(problem.classes, dtype=object)
    frames = []
    for res in results:
        for fr in res.folds:
            df = pd.DataFrame({
                "sequence_id": [problem.ids[i] for i in fr.test],
                "dataset": problem.dataset,
                "fold": np.full(len(fr.test), fr.fold, dtype=np.int32),
                "representation": representation,
                "classifier": res.classifier,
                "C": pd.array([fr.C] * len(fr.test), dtype="Float64"),
                "true_label": problem.labels[fr.test].astype(str),
                "predicted_label": classes[fr.predicted].astype(str),
            })
            for k, c in enumerate(problem.classes):
                df[f"decision_{c}"] = fr.decision[:, k].astype(np.float64)
            frames.append(df)
    df = pd.concat(frames, ignore_index=True)
    return pa.Table.from_pandas(df, preserve_index=False)


def classifier_metrics(res: CVResult) -> dict[str, Any]:
    """JSON block of one classifier: accuracies (fractions), C and sigma per fold, inner CV.

    ``inner_cv_mean_accuracy``: per outer fold, C -> mean inner accuracy (for ``svm_rbf_dtw``
    at the chosen width multiplier s, so its maximum is the best inner score of the whole
    grid); ``inner_cv_mean_accuracy_by_sigma``: per outer fold, s -> C -> mean inner accuracy
    (when more than one s was tried); ``sigma_scale_per_fold``: the chosen s.
    """
    s = res.summary
    out: dict[str, Any] = {
        "accuracy_per_fold": {str(f): a for f, a in s.per_fold.items()},
        "n_test_per_fold": {str(f): n for f, n in s.n_test.items()},
        "n_correct_per_fold": {str(f): n for f, n in s.n_correct.items()},
        "accuracy_mean_of_folds": s.mean_of_folds,
        "accuracy_std_of_folds": s.std_of_folds,
        "accuracy_pooled": s.pooled,
        "parameters": res.parameters,
    }
    if res.classifier in USES_C:
        out["C_per_fold"] = {str(f.fold): f.C for f in res.folds}
    if res.classifier in USES_SIGMA:
        out["sigma_per_fold"] = {str(f.fold): f.record["sigma"] for f in res.folds}
        out["sigma_scale_per_fold"] = {str(f.fold): f.record["sigma_scale"] for f in res.folds}
    inner = {str(f.fold): {str(c): v for c, v in f.record["inner_cv"]["scores"].items()}
             for f in res.folds if "inner_cv" in f.record}
    if inner:
        out["inner_cv_mean_accuracy"] = inner
    by_sigma = {str(f.fold): {str(s): {str(c): v for c, v in per_c.items()}
                              for s, per_c in f.record["inner_cv"]["scores_by_sigma"].items()}
                for f in res.folds
                if len(f.record.get("inner_cv", {}).get("scores_by_sigma", {})) > 1}
    if by_sigma:
        out["inner_cv_mean_accuracy_by_sigma"] = by_sigma
    return out


def fold_weights(fold_matrices: str | Path) -> dict[str, Any] | None:
    """The block weights of ``srbp dtw-folds`` (``DIR/_weights.json``) without their timings
    and index path (those of the run that fitted them), or ``None`` when the folder has none."""
    wfile = Path(fold_matrices) / "_weights.json"
    if not wfile.exists():
        return None
    weights = json.loads(wfile.read_text())
    for key in ("seconds", "index"):
        weights.pop(key, None)
    for fold in weights.get("folds", {}).values():
        fold.pop("seconds", None)
    return weights


def write_outputs(problem: Problem, name: str, results: Sequence[CVResult],
                  metrics: dict[str, Any], classifiers: Sequence[str], C_select: str,
                  out_predictions: str | Path, out_metrics: str | Path) -> None:
    """Write the predictions file (its metadata: what was evaluated, with which classifiers)
    and the metrics file of one evaluation, each atomically, predictions first."""
    table = predictions_table(problem, name, results)
    docs = dict(PREDICTION_DOCS)
    docs.update({f"decision_{c}": f"one-vs-all decision value of class {c} (nn1: minus the "
                 "distance to the nearest training sequence of the class)"
                 for c in problem.classes})
    table = with_metadata(table, {"kind": "predictions", "representation": name,
                                  "dataset": problem.dataset, "classes": list(problem.classes),
                                  "classifiers": list(classifiers), "C_select": C_select,
                                  "matrices": metrics["matrices"]}, docs)
    write_atomic(table, out_predictions)
    write_json_atomic(metrics, out_metrics)

