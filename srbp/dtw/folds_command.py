"""``srbp dtw-folds``: one DTW matrix per outer fold, block weights fitted on training folds.

Example (the paper's pose representation, RP + SRBP limb, each block weighted per fold so that
both carry equal variance on that fold's training frames)::

    srbp dtw-folds --index results/index/sbu.parquet \\
        --features results/features/sbu/rp/*.parquet \\
        --features results/features/sbu/srbp_limb/*.parquet \\
        --name srbp_paper_trainweighted --out results/dtw_folds/sbu/srbp_paper \\
        --threads 2 [--window 5] [--tile-size 256] [--previous DIR] [--summary FILE] \\
        [--transforms none log1p]

Writes ``<out>/fold<f>/`` (a matrix dataset per fold) and ``<out>/_weights.json``; evaluate
with ``srbp evaluate --fold-matrices <out>``. See :mod:`srbp.dtw.foldwise`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from srbp.cliutil import subcommand
from srbp.dtw.options import add_common_arguments
from srbp.io.atomic import write_json_atomic


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``srbp dtw-folds``: those of ``srbp dtw`` without scales and cache."""
    p.add_argument("--index", required=True, type=Path, help="dataset index Parquet (folds)")
    add_common_arguments(p, what="per-fold output (fold<f>/ ...)")


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``dtw-folds`` subcommand to ``subparsers``; dispatch to :func:`run`."""
    p = subcommand(subparsers, "dtw-folds",
                   "DTW matrices per fold, block weights fitted on training folds", __doc__)
    add_arguments(p)
    return p


def run(args: argparse.Namespace) -> int:
    """Compute the per-fold matrices, print (and optionally write) the JSON summary."""
    from srbp.dtw.foldwise import compute_fold_matrices  # numba, dask

    summary = compute_fold_matrices(
        args.index,
        [[Path(p) for p in block] for block in args.features],
        args.out,
        threads=args.threads,
        window=args.window,
        tile_size=args.tile_size,
        name=args.name,
        previous=args.previous,
        progress=not args.quiet,
        scheduler=args.scheduler,
        transforms=args.transforms,
        people=args.people,
    )
    summary = {"out": str(args.out), **summary}
    if args.summary:
        write_json_atomic(summary, args.summary)
    print(json.dumps(summary))
    return 0
