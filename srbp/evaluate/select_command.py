"""``srbp select``: nested model selection over the evaluations of one dataset.

    srbp select --metrics results/eval/sbu/*/metrics.json --out results/eval/sbu/selected.json

See :mod:`srbp.evaluate.selection`: per outer fold, the (evaluation, classifier) with the best
inner-CV accuracy on the training folds is chosen; the result is its accuracy on that fold.
"""

from __future__ import annotations

import argparse

from srbp.cliutil import subcommand
from srbp.evaluate.selection import select_files


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``select`` subcommand."""
    p = subcommand(subparsers, "select", "nested model selection (inner CV) across evaluations",
                   __doc__)
    p.add_argument("--metrics", nargs="+", required=True, help="metrics JSONs of one dataset")
    p.add_argument("--out", required=True, help="metrics JSON of the selection to write")
    p.add_argument("--name", default="selected",
                   help="representation name of the result (default: selected)")
    p.add_argument("--classifiers", nargs="+", default=None,
                   help="only these classifiers' results are candidates (default: every "
                        "classifier with inner-CV scores); each must be in every metrics file")
    return p


def run(args: argparse.Namespace) -> int:
    """Execute ``srbp select``."""
    select_files(args.metrics, args.out, args.classifiers, args.name)
    return 0
