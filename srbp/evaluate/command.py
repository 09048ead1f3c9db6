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
from pathlib import Path
from typing import Any

from srbp.cliutil import subcommand
from srbp.errors import ConfigError
from srbp.evaluate.classifiers import CLASSIFIERS
from srbp.evaluate.evaluation import STUDY_PROTOCOL, Options, Target, run_targets
from srbp.evaluate.retrieval import DEFAULT_KS

log = logging.getLogger(__name__)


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
    options = Options(args.index, list(args.classifiers), args.C, args.C_grid, C_select,
                      args.sigma_grid, list(args.ks), args.step, tuple(args.tag))
    run_targets(options, targets(args))
    return 0
