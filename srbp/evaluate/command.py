"""``srbp evaluate``: cross-validated classification and retrieval of one representation.

    srbp evaluate --index results/index/sbu.parquet --matrix results/dtw/sbu/jd --name jd \\
        --out-predictions jd.parquet --out-metrics jd.json

By default it runs the study's protocol, the defaults of the workflow's configuration
(``evaluation:`` in ``config/config.yaml``; :data:`STUDY_PROTOCOL`): the classifiers
``svm_linear nn1 svm_rbf_dtw``, C chosen per outer fold by inner leave-one-training-fold-out
CV over ``0.01 0.1 1 10 100``, and the RBF width multiplier s over ``0.5 1 2``. It prints the
protocol it uses. ``--C 1`` (alone) fixes C instead; ``--C-grid``, ``--sigma-grid`` and
``--classifiers`` replace the grids and the classifiers.

``--many JSON`` runs several such evaluations with the same options in one process (the
workflow's batches: every representation, every combination, each C or window sweep point over
the main representations); a matrix that several of them use is read once.

Outputs a predictions Parquet file (one row per tested sequence and classifier) and a metrics
JSON file (per classifier: per-fold accuracy, mean of per-fold accuracies, pooled accuracy,
C per fold, for ``svm_rbf_dtw`` the kernel widths and the width multiplier s per fold;
retrieval mAP and P@k; every parameter). Accuracies are fractions in 0..1. Matrices with people
unordered (``srbp dtw --people unordered``) give ``"people": "unordered"`` in the metrics (the
key is absent for people in file order); one evaluation cannot mix the two.

``--sigma-grid 0.5 1 2``: the ``svm_rbf_dtw`` kernel width is ``s`` times the median training
distance, ``s`` chosen per outer fold with C by the same inner CV (with ``--C-select fixed``,
``s`` alone when the grid has more than one value); default ``1`` (the median).

``--fold-matrices DIR`` (output of ``srbp dtw-folds``) replaces or complements ``--matrix``:
test fold ``f`` is evaluated with ``DIR/fold<f>/`` only (every fitted statistic, the inner CV,
the test distances and the retrieval queries of fold ``f``); further ``--matrix`` entries are
joined to it in distance space.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from srbp.errors import ConfigError
from srbp.evaluate.classifiers import (
    CLASSIFIERS,
    USES_C,
    USES_SIGMA,
    CVResult,
    check_sigma_grid,
    cross_validate,
)
from srbp.evaluate.protocol import NO_FOLD, Problem, make_problem
from srbp.evaluate.retrieval import DEFAULT_KS, RetrievalResult, evaluate_retrieval
from srbp.io.atomic import write_json_atomic as write_json
from srbp.io.parquet import with_metadata, write_atomic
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


def fold_matrix_dirs(directory: str | Path, index: pd.DataFrame) -> dict[int, Path]:
    """Outer fold -> ``directory/fold<f>`` for every non-null fold of ``index`` (all must exist)."""
    folds = sorted({int(f) for f in index["fold"].dropna()})
    out = {f: Path(directory) / f"fold{f}" for f in folds}
    missing = [str(p) for p in out.values() if not p.exists()]
    if missing:
        raise ConfigError(f"--fold-matrices {directory}: missing {', '.join(missing)}")
    return out


def read_matrix(path: str | Path) -> tuple[list[str], np.ndarray]:
    """``(ids, D)`` of a stored matrix (:func:`srbp.dtw.store.read_matrix`), float64."""
    from srbp.dtw.store import read_matrix as store_read

    ids, D = store_read(path)
    return [str(s) for s in ids], np.asarray(D, dtype=np.float64)


def matrices_people(paths: Sequence[str | Path]) -> str:
    """``"ordered"`` or ``"unordered"``: the people protocol shared by the matrices (from their
    manifests, :func:`srbp.dtw.store.matrix_people`); a mix stops with one line naming them."""
    from srbp.dtw.store import matrix_people

    found = {str(p): matrix_people(p) for p in paths}
    kinds = set(found.values())
    if len(kinds) > 1:
        raise ConfigError("the matrices of one evaluation mix people protocols: "
                          + ", ".join(f"{p} ({k})" for p, k in found.items()))
    return kinds.pop() if kinds else "ordered"


def excluded_sequences(matrices: Sequence[str | Path]) -> dict[str, str]:
    """Sequences the matrices left out (id -> reason, from their manifests; the reasons of
    several matrices joined with ``"; "``)."""
    from srbp.dtw.store import read_excluded

    out: dict[str, list[str]] = {}
    for m in matrices:
        for sid, why in read_excluded(m).items():
            reasons = out.setdefault(str(sid), [])
            if why not in reasons:
                reasons.append(why)
    return {sid: "; ".join(reasons) for sid, reasons in sorted(out.items())}


def drop_excluded(index: pd.DataFrame, excluded: Mapping[str, str], name: str) -> pd.DataFrame:
    """``index`` without the sequences of ``excluded`` (each one logged with its reason)."""
    if not excluded:
        return index
    drop = index["sequence_id"].astype(str).isin(set(excluded))
    for sid in sorted(index.loc[drop, "sequence_id"].astype(str)):
        log.warning("%s: sequence %s left out of the evaluation: %s", name, sid, excluded[sid])
    return index.loc[~drop].reset_index(drop=True)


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


def _finite(x: Any) -> Any:
    """JSON-safe: NaN / inf -> None, numpy scalars -> Python, recursively."""
    if isinstance(x, dict):
        return {str(k): _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(x) else None
    return x


def write_json_atomic(obj: Any, path: str | Path) -> Path:
    """Write ``obj`` as indented JSON (non-finite floats as null) atomically."""
    return write_json(_finite(obj), path)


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
        "kind": "evaluate_metrics",
        "representation": representation,
        "dataset": problem.dataset,
        "classes": list(problem.classes),
        "n_sequences": problem.n,
        "n_tested": int(np.sum(problem.folds != NO_FOLD)),
        "sequences_without_fold": no_fold,
        "parameters": {
            "classifiers": list(classifiers),
            "C_select": C_select,
            "C": float(C) if C_select == "fixed" else None,
            "C_grid": sorted(float(c) for c in C_grid) if C_grid else None,
            "sigma_grid": sigma_grid,
            "n_matrices": len(problem.matrices),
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
                         "fold f's matrices)" if fold_problems is not None else "shared",
        },
        "classifiers": {r.classifier: classifier_metrics(r) for r in results},
        "retrieval": retrieval.as_dict(),
    }
    log.info("%s: evaluated in %.2f s", representation, time.perf_counter() - t0)
    return results, metrics


def _tag(text: str) -> tuple[str, Any]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    k, v = text.split("=", 1)
    try:
        return k, json.loads(v)
    except json.JSONDecodeError:
        return k, v


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``evaluate`` subcommand."""
    from srbp.cliutil import subcommand

    p = subcommand(subparsers, "evaluate",
                   "cross-validated classification + retrieval of one representation", __doc__)
    p.add_argument("--index", required=True, help="dataset index Parquet file")
    p.add_argument("--matrix", nargs="+", default=[],
                   help="DTW matrix file(s); several are joined into ONE representation")
    p.add_argument("--fold-matrices", dest="fold_matrices", default=None,
                   help="directory of per-fold matrices (srbp dtw-folds: DIR/fold<f>/); test "
                        "fold f uses DIR/fold<f>/ for every fit and distance; --matrix "
                        "entries, if any, are joined to it in distance space")
    p.add_argument("--name", help="representation name (e.g. jd, srbp_paper)")
    p.add_argument("--many", type=_many, default=None, metavar="JSON",
                   help="several evaluations with the same options in one process (one "
                        "interpreter and scikit-learn start-up for all): a JSON list, or "
                        "@FILE holding one, of objects with name, matrix (list), "
                        "fold_matrices (optional), out_predictions, out_metrics, and "
                        "optionally step and tags (an object), which override --step and "
                        "add to --tag; replaces --name, --matrix, --fold-matrices, --out-*")
    study = STUDY_PROTOCOL
    p.add_argument("--classifiers", nargs="+", default=list(study["classifiers"]),
                   choices=CLASSIFIERS,
                   help=f"default: the study's {' '.join(study['classifiers'])}")
    p.add_argument("--C", type=float, default=None,
                   help="fixed SVM C (with no --C-select: fixed C instead of the inner CV)")
    p.add_argument("--C-grid", dest="C_grid", type=float, nargs="+", default=None,
                   help="candidate C values of the inner CV (default: the study's "
                        f"{' '.join(f'{c:g}' for c in study['C_grid'])})")
    p.add_argument("--C-select", dest="C_select", choices=("fixed", "inner_cv"), default=None,
                   help="fixed (use --C) or inner_cv (leave-one-training-fold-out over "
                        "--C-grid); default: fixed when --C is given, else inner_cv")
    p.add_argument("--sigma-grid", dest="sigma_grid", type=float, nargs="+", default=None,
                   help="svm_rbf_dtw width multipliers s (sigma = s x median training "
                        "distance), chosen with C by the inner CV (default: the study's "
                        f"{' '.join(f'{s:g}' for s in study['sigma_grid'])})")
    p.add_argument("--k", dest="ks", type=int, nargs="+", default=list(DEFAULT_KS),
                   help="retrieval precision cut-offs (default 1 5 10)")
    p.add_argument("--step", type=float, help="feature-point sampling step (m), for sweeps")
    p.add_argument("--tag", type=_tag, action="append", default=[],
                   help="extra KEY=VALUE (JSON value) stored in the metrics file")
    p.add_argument("--out-predictions", help="predictions Parquet to write")
    p.add_argument("--out-metrics", help="metrics JSON to write")


@dataclass(frozen=True)
class Target:
    """One evaluation: a representation's matrices and the two files it writes."""

    name: str
    matrix: tuple[str, ...]
    fold_matrices: str | None
    out_predictions: str
    out_metrics: str
    #: this evaluation's --step and --tag entries (over the shared ones)
    step: float | None = None
    tags: tuple[tuple[str, Any], ...] = ()


_TARGET_KEYS = {"name", "matrix", "fold_matrices", "out_predictions", "out_metrics", "step",
                "tags"}


def _many(text: str) -> list[Target]:
    """Parse ``--many``: a JSON list (or ``@FILE``) of evaluation objects."""
    source = ""
    if text.startswith("@"):
        source = f"{text[1:]}: "
        try:
            text = Path(text[1:]).read_text()
        except OSError as exc:
            raise argparse.ArgumentTypeError(f"{source}{exc.strerror}") from None
    try:
        items = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"{source}not JSON ({exc})") from None
    if not isinstance(items, list) or not items:
        raise argparse.ArgumentTypeError(f"{source}expected a non-empty JSON list")

    def fail(k: int, what: str) -> argparse.ArgumentTypeError:
        return argparse.ArgumentTypeError(f"{source}item {k}: {what}")

    def path(k: int, item: dict, key: str) -> str:
        value = item[key]
        if not isinstance(value, str) or not value:
            raise fail(k, f"{key} must be a non-empty string, got {json.dumps(value)}")
        return value

    out = []
    for k, item in enumerate(items):
        if not isinstance(item, dict):
            raise fail(k, "expected an object")
        unknown = sorted(set(item) - _TARGET_KEYS)
        missing = sorted({"name", "out_predictions", "out_metrics"} - set(item))
        if unknown or missing:
            raise fail(k, "; ".join(x for x in (
                f"unknown keys {unknown}" if unknown else "",
                f"missing keys {missing}" if missing else "") if x))
        matrix = item.get("matrix", [])
        if not isinstance(matrix, list) or not all(isinstance(m, str) and m for m in matrix):
            raise fail(k, f"matrix must be a list of paths, got {json.dumps(matrix)}")
        folds = item.get("fold_matrices")
        if folds is not None:
            folds = path(k, item, "fold_matrices")
        if not matrix and folds is None:
            raise fail(k, "give matrix and/or fold_matrices")
        step = item.get("step")
        if step is not None and (isinstance(step, bool) or not isinstance(step, int | float)):
            raise fail(k, f"step must be a number of metres, got {json.dumps(step)}")
        tags = item.get("tags", {})
        if not isinstance(tags, dict):
            raise fail(k, f"tags must be an object, got {json.dumps(tags)}")
        out.append(Target(path(k, item, "name"), tuple(matrix), folds,
                          path(k, item, "out_predictions"), path(k, item, "out_metrics"),
                          None if step is None else float(step), tuple(tags.items())))
    seen: dict[str, int] = {}
    for k, t in enumerate(out):
        for o in (t.out_predictions, t.out_metrics):
            if o in seen:
                raise fail(k, f"writes {o}, as item {seen[o]} does" if seen[o] != k
                           else f"writes {o} twice")
            seen[o] = k
    return out


def targets(args: argparse.Namespace) -> list[Target]:
    """The evaluations of one ``srbp evaluate`` call: ``--many``, or the single one."""
    if args.many is not None:
        given = [f"--{k.replace('_', '-')}" for k in ("name", "fold_matrices",
                 "out_predictions", "out_metrics") if getattr(args, k) is not None]
        if args.matrix:
            given.append("--matrix")
        if given:
            raise ConfigError(f"--many replaces {', '.join(given)}; give them per evaluation")
        return list(args.many)
    missing = [f"--{k.replace('_', '-')}" for k in ("name", "out_predictions", "out_metrics")
               if getattr(args, k) is None]
    if missing:
        raise ConfigError(f"give {', '.join(missing)} (or --many)")
    if not args.matrix and not args.fold_matrices:  # --many items are checked when parsed
        raise ConfigError(f"{args.name}: give --matrix and/or --fold-matrices")
    return [Target(args.name, tuple(args.matrix), args.fold_matrices, args.out_predictions,
                   args.out_metrics)]


def resolve_protocol(args: argparse.Namespace) -> str:
    """Fill the study's defaults into ``args`` (C grid, sigma grid, C) and say which apply.

    Returns the C selection (``fixed`` or ``inner_cv``); logs one line naming the protocol and
    whether it is the study's (the workflow's defaults) or not.
    """
    C_select = args.C_select or ("fixed" if args.C is not None and args.C_grid is None
                                 else "inner_cv")
    if C_select == "fixed" and args.C is None:
        raise ConfigError("--C-select fixed needs --C")
    if args.C is None:
        args.C = 1.0
    if args.C_grid is None and C_select == "inner_cv":
        args.C_grid = list(STUDY_PROTOCOL["C_grid"])
    if args.sigma_grid is None and "svm_rbf_dtw" in args.classifiers:
        args.sigma_grid = list(STUDY_PROTOCOL["sigma_grid"])
    study = (C_select == "inner_cv"
             and list(args.classifiers) == STUDY_PROTOCOL["classifiers"]
             and [float(c) for c in args.C_grid] == STUDY_PROTOCOL["C_grid"]
             and [float(s) for s in args.sigma_grid or []] == STUDY_PROTOCOL["sigma_grid"])
    how = (f"C by inner CV over {' '.join(f'{c:g}' for c in args.C_grid)}"
           if C_select == "inner_cv" else f"fixed C = {args.C:g}")
    if "svm_rbf_dtw" in args.classifiers:
        how += f", s over {' '.join(f'{s:g}' for s in args.sigma_grid)}"
    log.info("protocol: %s; %s (%s)", " ".join(args.classifiers), how,
             "the study's, as the workflow runs it" if study
             else "NOT the study's protocol: the workflow's figures differ")
    return C_select


def run(args: argparse.Namespace) -> int:
    """Execute ``srbp evaluate``: every target, in order, each output written atomically."""
    C_select = resolve_protocol(args)
    todo = targets(args)
    index = pq.read_table(args.index).to_pandas()
    matrices: dict[str, tuple[list[str], np.ndarray]] = {}

    def read_once(path: str | Path) -> tuple[list[str], np.ndarray]:
        # read-only, so that no evaluation can change what the next one reads
        if str(path) not in matrices:
            ids, D = read_matrix(path)
            D.flags.writeable = False
            matrices[str(path)] = (ids, D)
        return matrices[str(path)]

    for t in todo:
        run_target(args, index, t, C_select, read_once)
    return 0


def run_target(args: argparse.Namespace, index: pd.DataFrame, t: Target, C_select: str,
               read: Callable[[str | Path], tuple[list[str], np.ndarray]] = read_matrix
               ) -> None:
    """Evaluate one target with the shared options of ``args``; write its two files.

    ``read``: ``path -> (ids, D)`` (:func:`read_matrix`, or a reader that keeps what it read).
    Sequences of the index that a matrix left out (recorded in its manifest with the reason,
    e.g. no valid frame) are left out of the evaluation and named in the metrics
    (``excluded_sequences``); any other sequence a matrix lacks is an error.
    """
    index_ids = [str(s) for s in index["sequence_id"]]
    mats = [read(p) for p in t.matrix]
    fold_problems = None
    matrices = [str(p) for p in t.matrix]
    fold_dirs = fold_matrix_dirs(t.fold_matrices, index) if t.fold_matrices else {}
    excluded = excluded_sequences([*t.matrix, *fold_dirs.values()])
    index = drop_excluded(index, excluded, t.name)
    if t.fold_matrices:
        fold_problems = {f: make_problem(index, [read(d), *mats])
                         for f, d in fold_dirs.items()}
        problem = fold_problems[min(fold_problems)]
        matrices = [str(Path(t.fold_matrices) / "fold{f}"), *matrices]
    else:
        problem = make_problem(index, mats)
    results, metrics = evaluate(problem, t.name, args.classifiers, C=args.C,
                                C_grid=args.C_grid, C_select=C_select, ks=args.ks,
                                fold_problems=fold_problems, sigma_grid=args.sigma_grid)
    outs = [t.out_metrics, t.out_predictions]
    metrics["excluded_sequences"] = {sid: excluded[sid] for sid in sorted(excluded)
                                     if sid in set(index_ids)}
    metrics["paths"] = "relative to the results folder (the folder holding the index, the "
    metrics["paths"] += "matrices and this file)"
    metrics["index"] = recorded_one(args.index, outs)
    metrics["matrices"] = recorded(matrices, outs)
    if t.fold_matrices:
        metrics["fold_matrices"] = recorded_one(t.fold_matrices, outs)
        wfile = Path(t.fold_matrices) / "_weights.json"
        if wfile.exists():
            weights = json.loads(wfile.read_text())
            for key in ("seconds", "index"):  # (timings and paths of another file's run)
                weights.pop(key, None)
            for fold in weights.get("folds", {}).values():
                fold.pop("seconds", None)
            metrics["fold_weights"] = weights
    people = matrices_people([*t.matrix, *fold_dirs.values()] if t.fold_matrices else t.matrix)
    if people != "ordered":  # absent = people in file order, as in earlier versions
        metrics["people"] = people
    metrics["step"] = t.step if t.step is not None else args.step
    metrics["tags"] = {**dict(args.tag), **dict(t.tags)}
    table = predictions_table(problem, t.name, results)
    docs = dict(PREDICTION_DOCS)
    docs.update({f"decision_{c}": f"one-vs-all decision value of class {c} (nn1: minus the "
                 "distance to the nearest training sequence of the class)"
                 for c in problem.classes})
    table = with_metadata(table, {"kind": "predictions", "representation": t.name,
                                  "dataset": problem.dataset, "classes": list(problem.classes),
                                  "classifiers": list(args.classifiers), "C_select": C_select,
                                  "matrices": metrics["matrices"]}, docs)
    write_atomic(table, t.out_predictions)
    write_json_atomic(metrics, t.out_metrics)
    for name, block in metrics["classifiers"].items():
        log.info("%s %s: mean of folds %.4f, pooled %.4f", t.name, name,
                 block["accuracy_mean_of_folds"], block["accuracy_pooled"])
    log.info("%s retrieval: mAP %.4f", t.name, metrics["retrieval"]["mAP"])
