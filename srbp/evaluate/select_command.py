"""``srbp select``: nested model selection over the evaluations of one dataset.

    srbp select --metrics results/eval/sbu/*/metrics.json --out results/eval/sbu/selected.json

See :mod:`srbp.evaluate.selection`: per outer fold, the (evaluation, classifier) with the best
inner-CV accuracy on the training folds is chosen; the result is its accuracy on that fold.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

log = logging.getLogger(__name__)


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``select`` subcommand."""
    from srbp.cliutil import subcommand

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
    from srbp.evaluate.command import write_json_atomic
    from srbp.evaluate.selection import SELECTED, select

    metrics = []
    for path in args.metrics:
        m = json.loads(Path(path).read_text())
        m["_path"] = str(path)
        metrics.append(m)
    result = select(metrics, args.classifiers, args.name)
    from srbp.io.paths import recorded

    result["metrics_files"] = recorded(args.metrics, [args.out])  # relative: srbp.io.paths
    write_json_atomic(result, args.out)
    block = result["classifiers"][SELECTED]
    for fold, choice in block["choice_per_fold"].items():
        log.info("fold %s: %s (inner %.4f) -> test %.4f", fold, choice,
                 block["inner_score_per_fold"][fold], block["accuracy_per_fold"][fold])
    log.info("selected by inner CV: mean of folds %.4f over %d candidates",
             block["accuracy_mean_of_folds"], len(result["candidates"]))
    return 0
