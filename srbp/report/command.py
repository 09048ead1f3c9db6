"""``srbp report``: Table 1, predictions, confusion matrices, Figures 2 and 3, summary skeleton.

Every output has a stable name under ``--out`` (suitable for ``snakemake --report``):
``table1.md``, ``table1.csv``, ``predictions.parquet``, ``confusion.csv``,
``confusion_<dataset>_<representation>.png``, ``figure2.csv``,
``figure2_accuracy_vs_step.png``, ``figure3_pose_<name>.png``,
``figure3_sequence_<name>.png``, ``figure3_ratios.csv``, ``figure3_ratios.json``,
``timings.csv``, ``summary.md`` (see :mod:`srbp.report.build`).

``srbp figure3`` writes Figure 3 alone (it needs features and matrices, no evaluation), so
that the workflow draws it while the evaluations run; ``srbp report --figure3-ratios`` then
lists its files in the summary.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from srbp.cliutil import pairs, subcommand
from srbp.report.arguments import add_figure3_arguments, add_list, figure3_inputs
from srbp.report.build import ReportInputs, build_report, remove_other_files

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``report`` subcommand."""
    p = subcommand(subparsers, "report", "Table 1, figures and summary from evaluations",
                   __doc__)
    add_list(p, "--metrics", "metrics JSONs of evaluate")
    add_list(p, "--not-evaluated", "datasets the study did not evaluate, and why (one line "
             "each in the summary and Table 1)", "DATASET=WHY")
    add_list(p, "--predictions", "predictions Parquets")
    add_list(p, "--sweep-metrics", "metrics JSONs of the step sweep (each carries its step)")
    add_list(p, "--param-sweep-metrics",
             "metrics JSONs of the C and window sweeps (<evaluation>.C<c>, .w<w>)")
    p.add_argument("--classifier", default="svm_linear",
                   help="classifier of Table 1, the confusions and Figure 2")
    add_list(p, "--row-map", "representation -> paper row (JD | 'SRBP only' | 'JD and SRBP'); "
             "added to the defaults jd, srbp_paper, jd+srbp_paper", "REPR=ROW")
    add_list(p, "--set-map", "dataset -> paper set ('Set 1' | 'Set 2'); added to the defaults "
             "sbu=Set 1, sbu_noisy=Set 2", "DATASET=SET")
    p.add_argument("--confusion-all", action="store_true",
                   help="confusion matrices for every representation, not only the paper rows")
    add_list(p, "--confusion-rows", "the evaluations whose confusion matrices are drawn (and "
             "their people-unordered twins; the workflow passes evaluation.main); default the "
             "paper rows", "NAME")
    add_figure3_arguments(p)
    add_list(p, "--figure3-ratios", "figure3_ratios.json of a Figure 3 written by srbp "
             "figure3: its files are listed in the summary", "JSON")
    add_list(p, "--dataset-indexes", "every dataset's index: the capture groups its metadata "
             "lists as quarantined get a summary section", "PARQUET")
    add_list(p, "--queries", "answers of srbp query for the inbox (results/queries/<inbox>/"
             "<library>.parquet): a summary section lists them", "PARQUET")
    p.add_argument("--benchmarks", help="folder of Snakemake benchmark TSVs (column s)")
    p.add_argument("--notes", help="markdown file (on the gap to the paper) pasted into the "
                   "Notes section of summary.md when a dataset of the run is one of the paper's")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--remove-others", action="store_true",
                   help="remove every other entry of --out (files of an earlier run's report; "
                        "the workflow's report job passes it)")


def run(args: argparse.Namespace) -> int:
    """Execute ``srbp report``."""
    names = build_report(ReportInputs(
        metrics=args.metrics, predictions=args.predictions, sweep_metrics=args.sweep_metrics,
        param_sweep_metrics=args.param_sweep_metrics, classifier=args.classifier,
        row_map=pairs(args.row_map, "--row-map"), set_map=pairs(args.set_map, "--set-map"),
        confusion_all=args.confusion_all, confusion_rows=tuple(args.confusion_rows),
        not_evaluated=pairs(args.not_evaluated, "--not-evaluated"),
        figure3=figure3_inputs(args), figure3_ratios=args.figure3_ratios,
        queries=args.queries, indexes=args.dataset_indexes,
        benchmarks=args.benchmarks, notes=args.notes), Path(args.out))
    if args.remove_others:
        remove_other_files(Path(args.out), names)
    log.info("report: %d files under %s", len(names), args.out)
    return 0
