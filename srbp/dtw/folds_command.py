"""``srbp dtw-folds``: one DTW matrix per outer fold, block weights fitted on training folds.

Example (the paper's pose representation, RP + SRBP limb, each block weighted per fold so that
both carry equal variance on that fold's training frames)::

    srbp dtw-folds --index results/index/sbu.parquet \\
        --features results/features/sbu/rp/*.parquet \\
        --features results/features/sbu/srbp_limb/*.parquet \\
        --name srbp_paper_trainweighted --out results/dtw_folds/sbu/srbp_paper \\
        --threads 2 [--window 5] [--tile-size 256] [--previous DIR] [--summary FILE]

Writes ``<out>/fold<f>/`` (a matrix dataset per fold) and ``<out>/_weights.json``; evaluate
with ``srbp evaluate --fold-matrices <out>``. See :mod:`srbp.dtw.foldwise`.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

log = logging.getLogger(__name__)


def _positive(text: str) -> int:
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``srbp dtw-folds``."""
    p.add_argument("--index", required=True, type=Path, help="dataset index Parquet (folds)")
    p.add_argument(
        "--features",
        nargs="+",
        action="append",
        required=True,
        type=Path,
        help="feature Parquet files of one feature set (one block); repeat per block",
    )
    p.add_argument("--name", default=None, help="representation name (default: joined names)")
    p.add_argument("--out", required=True, type=Path, help="output directory (fold<f>/ ...)")
    p.add_argument(
        "--window",
        type=_positive,
        default=None,
        help="Sakoe-Chiba window in frames (dtaidistance convention); default: no band",
    )
    p.add_argument("--threads", type=_positive, default=1, help="threads")
    p.add_argument("--tile-size", type=_positive, default=256, help="sequences per tile side")
    p.add_argument("--scheduler", default=None, help="distributed scheduler address (optional)")
    p.add_argument(
        "--previous",
        type=Path,
        default=None,
        help="earlier output directory whose fold matrices are reused when keyed the same",
    )
    p.add_argument("--summary", type=Path, default=None, help="also write the JSON summary here")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``dtw-folds`` subcommand to ``subparsers``; dispatch to :func:`run`."""
    p = subparsers.add_parser(
        "dtw-folds",
        help="DTW matrices per fold, block weights fitted on training folds",
        description=__doc__.split("\n\n")[0],
    )
    add_arguments(p)
    return p


def run(args: argparse.Namespace) -> int:
    """Compute the per-fold matrices, print (and optionally write) the JSON summary."""
    from srbp.dtw.foldwise import compute_fold_matrices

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
    )
    summary = {"out": str(args.out), **summary}
    if args.summary:
        from srbp.io.atomic import write_text_atomic

        write_text_atomic(json.dumps(summary, indent=2) + "\n", args.summary)
    print(json.dumps(summary))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point (``python -m srbp.dtw.folds_command``)."""
    parser = argparse.ArgumentParser(prog="srbp dtw-folds", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    logging.basicConfig(level=logging.INFO, stream=sys.stderr)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
