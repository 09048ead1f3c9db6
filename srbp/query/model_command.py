"""``srbp model``: train one evaluation's classifiers on every labelled sequence and persist them.

Example (what the workflow's ``models`` rule runs)::

    srbp model --index results/index/sbu.parquet --spec @spec.json \\
        --out results/models/sbu/jd --C-grid 0.01 0.1 1 10 100 --sigma-grid 0.5 1 2

``--spec`` (JSON, or ``@FILE``): ``{"dataset", "evaluation", "people": "ordered" |
"unordered", "representations": [{"name", "matrix": DTW matrix folder, "features": [{"name",
"spec": feature-set config}], "transforms", "scales", "window"}]}``; the matrix's stored
digest must be the one these feature sets, transforms and scales give (else the spec does not
describe the matrix and the command refuses).

``--selected selected.json`` (output of ``srbp select``): the spec then maps evaluation names
to such specs (``{"dataset", "people", "candidates": {name: {"people", "representations":
[...]}}}``; a candidate's ``people``, when given, is the model's)
and the model is the nested selection's winner: the candidate (evaluation / classifier) chosen
in the most outer folds (ties: the higher sum of its inner-CV scores in those folds, then name
order), retrained on every labelled sequence, its classifier the model's primary one.

C and the RBF width multiplier are chosen by the same leave-one-fold-out inner CV over the
folds as ``srbp evaluate`` (:func:`srbp.query.model.fit`). Sequences without a fold are not
trained on (the inner CV cannot place them).

The model also stores, from the training sequences only, what lets ``srbp query`` answer
``unknown`` (:mod:`srbp.query.unknown`): per representation the library's leave-one-fold-out
nearest-neighbour distances, per classifier a Platt calibration of its decision values fitted
by the same inner CV, and the thresholds ``--max-nn-percentile`` (a capture whose
nearest-neighbour distance is above this percentile of the library's is outside it) and
``--min-probability`` (the predicted class's calibrated probability must reach it).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from srbp.errors import ConfigError
from srbp.evaluate.classifiers import CLASSIFIERS
from srbp.io.jsonfile import json_safe
from srbp.query.training import job_of, train
from srbp.query.unknown import MAX_NN_PERCENTILE, MIN_PROBABILITY, check_thresholds


def _json_arg(text: str) -> Any:
    if text.startswith("@"):
        try:
            text = Path(text[1:]).read_text()
        except OSError as exc:
            raise argparse.ArgumentTypeError(f"{text[1:]}: {exc.strerror}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not JSON ({exc})") from None


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``model`` subcommand."""
    p = subparsers.add_parser("model", help="train and persist one evaluation's classifiers",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("--index", required=True, help="dataset index Parquet file")
    p.add_argument("--spec", required=True, type=_json_arg, metavar="JSON",
                   help="what to train on (JSON or @FILE; see srbp.query.model_command)")
    p.add_argument("--selected", default=None,
                   help="selected.json of srbp select: train the nested selection's winner")
    p.add_argument("--out", required=True, type=Path, help="model folder to write")
    p.add_argument("--classifiers", nargs="+", default=["svm_linear", "svm_rbf_dtw", "nn1"],
                   choices=CLASSIFIERS)
    p.add_argument("--primary", default=None,
                   help="classifier whose prediction srbp query reports (default: the first)")
    p.add_argument("--C-grid", dest="C_grid", type=float, nargs="+", default=None,
                   help="candidate C values (inner CV); default: the fixed --C")
    p.add_argument("--C", type=float, default=1.0, help="fixed C without --C-grid")
    p.add_argument("--C-select", dest="C_select", choices=("fixed", "inner_cv"), default=None,
                   help="fixed (--C) or inner_cv (over --C-grid); default: inner_cv when "
                        "--C-grid is given (the options of srbp evaluate)")
    p.add_argument("--sigma-grid", dest="sigma_grid", type=float, nargs="+", default=None,
                   help="svm_rbf_dtw width multipliers (inner CV), default 1")
    p.add_argument("--max-nn-percentile", dest="max_nn_percentile", type=float,
                   default=MAX_NN_PERCENTILE,
                   help="srbp query answers 'unknown' for a capture whose nearest-neighbour "
                        "distance is above this percentile (0-100) of the library's own "
                        f"leave-one-fold-out nearest-neighbour distances ({MAX_NN_PERCENTILE:g})")
    p.add_argument("--min-probability", dest="min_probability", type=float,
                   default=MIN_PROBABILITY,
                   help="... or whose predicted class has a calibrated probability below this "
                        f"(0-1; {MIN_PROBABILITY:g})")


def run(args: argparse.Namespace) -> int:
    """Train, write the model folder, print a JSON summary line."""
    C_select = args.C_select or ("inner_cv" if args.C_grid else "fixed")
    check_thresholds(args.max_nn_percentile, args.min_probability)
    if C_select == "inner_cv" and not args.C_grid:
        raise ConfigError("--C-select inner_cv needs --C-grid")
    summary = train(args.index, args.spec, job_of(args.spec, args.selected, args.out), args.out,
                    args.classifiers, args.primary,
                    C_grid=args.C_grid if C_select == "inner_cv" else None,
                    sigma_grid=args.sigma_grid, C=args.C,
                    thresholds={"max_nn_percentile": args.max_nn_percentile,
                                "min_probability": args.min_probability})
    print(json.dumps(json_safe(summary)))
    return 0
