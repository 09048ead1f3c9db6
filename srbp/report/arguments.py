"""Command-line options that ``srbp report`` and ``srbp figure3`` share, and their parsing."""

from __future__ import annotations

import argparse

from srbp.cliutil import pairs
from srbp.report.figure3 import Figure3Inputs
from srbp.report.similarity import POSE_CHOICES


def add_list(p: argparse.ArgumentParser, flag: str, text: str, metavar: str | None = None
             ) -> None:
    """Add option ``flag`` taking zero or more values (default: none)."""
    p.add_argument(flag, nargs="*", default=[], metavar=metavar, help=text)


def add_figure3_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of Figure 3's inputs (:class:`~srbp.report.figure3.Figure3Inputs`)."""
    p.add_argument("--index", help="dataset index Parquet (labels for Figure 3)")
    add_list(p, "--fig3-features", "per-frame feature files for pose-level Figure 3; PARQUET "
             "may be comma-separated paths or a quoted glob (one file per group)",
             "NAME=PARQUET")
    add_list(p, "--fig3-unordered", "--fig3-features names whose pose distances are the "
             "minimum over the permutations of the people (people unordered)", "NAME")
    add_list(p, "--fig3-matrices", "DTW matrices for sequence-level Figure 3", "NAME=MATRIX")
    p.add_argument("--pose-choice", choices=POSE_CHOICES, default="middle",
                   help="representative pose per sequence (default: temporal middle frame)")
    add_list(p, "--pose-columns", "feature columns (regex) used for a pose set; default all",
             "NAME=REGEX")


def figure3_inputs(args: argparse.Namespace) -> Figure3Inputs:
    """The :class:`~srbp.report.figure3.Figure3Inputs` of the options of
    :func:`add_figure3_arguments`."""
    return Figure3Inputs(args.index, pairs(args.fig3_features, "--fig3-features"),
                         pairs(args.fig3_matrices, "--fig3-matrices"), args.pose_choice,
                         pairs(args.pose_columns, "--pose-columns"), tuple(args.fig3_unordered))
