"""``srbp dtw``: the DTW distance matrix of one feature set, as a tiled Parquet dataset.

Example::

    srbp dtw --features results/features/sbu/jd/*.parquet --out results/dtw/sbu/jd \\
        --threads 2 --tile-size 256 [--window 5] [--previous results/dtw/sbu/jd] \\
        [--scheduler tcp://host:8786] [--summary results/dtw/sbu/jd.json]

Also runnable as ``python -m srbp.dtw.command ...``.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from srbp.dtw.store import feature_metadata, load_feature_sequences
from srbp.dtw.tiles import MatrixKey, compute_matrix_dataset

log = logging.getLogger(__name__)


def _positive(text: str) -> int:
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``srbp dtw``."""
    p.add_argument(
        "--features",
        nargs="+",
        required=True,
        type=Path,
        help="feature Parquet files of ONE feature set (one per capture group)",
    )
    p.add_argument("--out", required=True, type=Path, help="matrix dataset directory to write")
    p.add_argument(
        "--window",
        type=_positive,
        default=None,
        help="Sakoe-Chiba window in frames, dtaidistance convention (1 = diagonal only; "
        "= tslearn sakoe_chiba_radius + 1); default: no band",
    )
    p.add_argument("--threads", type=_positive, default=1, help="threads (local scheduler)")
    p.add_argument("--tile-size", type=_positive, default=256, help="sequences per tile side")
    p.add_argument("--scheduler", default=None, help="distributed scheduler address (optional)")
    p.add_argument(
        "--previous",
        type=Path,
        default=None,
        help="earlier matrix dataset whose distances are reused when keyed the same",
    )
    p.add_argument("--summary", type=Path, default=None, help="also write a JSON summary here")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``dtw`` subcommand to ``subparsers``; dispatch to :func:`run`."""
    p = subparsers.add_parser(
        "dtw",
        help="DTW distance matrix of a feature set (tiled Parquet dataset)",
        description=__doc__.split("\n\n")[0],
    )
    add_arguments(p)
    return p


def run(args: argparse.Namespace) -> int:
    """Load the features, compute (or complete) the matrix, print a JSON summary; exit code."""
    paths = [Path(p) for p in args.features]
    meta = feature_metadata(paths)
    ids, seqs, excluded = load_feature_sequences(paths)
    key = MatrixKey(meta["feature_set"], meta["params_digest"], args.window)
    res = compute_matrix_dataset(
        ids,
        seqs,
        args.out,
        key,
        tile_size=args.tile_size,
        n_jobs=args.threads,
        scheduler=args.scheduler,
        previous=args.previous,
        progress=not args.quiet,
    )
    summary = {
        "out": str(res.path),
        **key.as_dict(),
        "sequences": len(ids),
        "excluded": excluded,
        "evaluations": res.evaluations,
        "pairs_reused": res.pairs_reused,
        "tiles": res.tiles_total,
        "tiles_resumed": res.tiles_resumed,
        "exact_cells": res.exact_cells,
        "cells": res.cells,
        "seconds": round(res.seconds, 3),
        "reuse": res.reuse_note,
    }
    if args.summary:
        args.summary.parent.mkdir(parents=True, exist_ok=True)
        args.summary.write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps(summary))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point (``python -m srbp.dtw.command``)."""
    parser = argparse.ArgumentParser(prog="srbp dtw", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    logging.basicConfig(level=logging.INFO, stream=sys.stderr)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
