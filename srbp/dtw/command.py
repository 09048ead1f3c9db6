"""``srbp dtw``: the DTW distance matrix of one feature set, as a tiled Parquet dataset.

Example::

    srbp dtw --features results/features/sbu/jd/*.parquet --out results/dtw/sbu/jd \\
        --threads 2 --tile-size 256 [--window 5] [--previous results/dtw/sbu/jd] \\
        [--scheduler tcp://host:8786] [--summary results/dtw/sbu/jd.json]

Several feature sets are joined frame by frame (one block each) when ``--features`` is given
more than once, e.g. the paper's pose representation RP + SRBP limb::

    srbp dtw --features results/features/sbu/rp/*.parquet \\
             --features results/features/sbu/srbp_limb/*.parquet --out results/dtw/sbu/srbp_paper

``--transforms none log1p`` passes each block's per-frame values through a transform before
its scale and the join (:mod:`srbp.dtw.transforms`; part of the matrix's parameter digest).

``--cache DIR`` keeps a copy (hard links) of the finished matrix in ``DIR`` and reuses it on
the next run: Snakemake deletes a job's declared outputs before it runs, so the reusable copy
must live outside them. The copy is checked before it is reused (every part its manifest lists
present, with the recorded row count); a damaged copy is logged and recomputed.

Two processes writing one ``--out`` (or one ``--cache``) do not interleave: the second waits
for the first's lock (logged), then writes its own complete matrix (:mod:`srbp.io.lock`).

"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from srbp.cliutil import subcommand
from srbp.dtw.options import add_common_arguments


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``srbp dtw``."""
    add_common_arguments(p)
    p.add_argument(
        "--scales",
        nargs="+",
        type=float,
        default=None,
        help="one factor per --features block, multiplying its values before DTW (default 1)",
    )
    p.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="folder keeping a reusable copy of the matrix across runs (implies --previous)",
    )


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``dtw`` subcommand to ``subparsers``; dispatch to :func:`run`."""
    p = subcommand(subparsers, "dtw", "DTW distance matrix of a feature set (tiled Parquet "
                   "dataset)", __doc__)
    add_arguments(p)
    return p


def run(args: argparse.Namespace) -> int:
    """Compute (or complete) the matrix (:func:`srbp.dtw.build.build_matrix`), print its JSON
    summary; exit code."""
    from srbp.dtw.build import build_matrix  # numba, dask

    summary = build_matrix(args.features, args.out, name=args.name, scales=args.scales,
                           transforms=args.transforms, people=args.people, window=args.window,
                           threads=args.threads, tile_size=args.tile_size,
                           scheduler=args.scheduler, previous=args.previous, cache=args.cache,
                           progress=not args.quiet, summary_path=args.summary)
    print(json.dumps(summary))
    return 0
