"""``srbp figure3``: Figure 3 alone (similarity matrices of poses and sequences, their ratios).

It needs the index, per-frame features and DTW matrices, no evaluation, so the workflow draws it
while the evaluations run. Same files as ``srbp report`` with ``--fig3-*``:
``figure3_pose_<name>.png``, ``figure3_sequence_<name>.png``, ``figure3_ratios.csv`` and
``figure3_ratios.json`` (see :mod:`srbp.report.figure3`); ``srbp report --figure3-ratios``
then lists its files in the summary.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from srbp.cliutil import subcommand
from srbp.errors import ConfigError
from srbp.report.arguments import add_figure3_arguments, figure3_inputs
from srbp.report.figure3 import figure3_files

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``figure3`` subcommand (Figure 3 alone; it needs no evaluation)."""
    p = subcommand(subparsers, "figure3",
                   "Figure 3: similarity matrices of poses and sequences, with ratios", __doc__)
    add_figure3_arguments(p)
    p.add_argument("--out", required=True, help="output folder")


def run(args: argparse.Namespace) -> int:
    """Execute ``srbp figure3``."""
    inputs = figure3_inputs(args)
    if not inputs.wanted:
        raise ConfigError("give --fig3-features and/or --fig3-matrices")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written = figure3_files(inputs, out)
    log.info("figure3: %d files under %s", len(written), out)
    return 0
