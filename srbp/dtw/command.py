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
import hashlib
import json
import logging
from contextlib import ExitStack
from pathlib import Path

import numpy as np

# The heavy modules (numba kernels, dask) are imported inside the functions that use them, so
# that building the ``srbp`` parser stays fast for every other subcommand.

log = logging.getLogger(__name__)


def load_block_arrays(
    blocks: list[list[Path]],
) -> tuple[list[str], list[list[np.ndarray]], dict[str, str], list[dict]]:
    """Load one or more feature sets, unjoined.

    Returns ``(ids, per_block, excluded, metas)``: the ids present in every block (sorted),
    ``per_block[b][i]`` the ``(T_i, K_b)`` float64 sequence of ``ids[i]`` in block ``b`` (equal
    frame counts across blocks are checked), the excluded ids with reasons, and each block's
    feature metadata (``feature_set``, ``params_digest``, ...).
    """
    from srbp.dtw.store import feature_metadata, load_feature_sequences
    from srbp.errors import DTWInputError

    loaded = []
    metas = []
    excluded: dict[str, str] = {}
    for block in blocks:
        metas.append(feature_metadata(block))
        ids, seqs, exc = load_feature_sequences(block)
        excluded.update({k: f"{metas[-1]['feature_set']}: {v}" for k, v in exc.items()})
        loaded.append(dict(zip(ids, seqs, strict=True)))
    common = sorted(set.intersection(*(set(d) for d in loaded)))
    for d, meta in zip(loaded, metas, strict=True):
        for sid in sorted(set(d) - set(common)):
            excluded.setdefault(sid, f"missing from another feature set than {meta['feature_set']}")
    for sid in common:
        if len({len(d[sid]) for d in loaded}) != 1:
            raise DTWInputError(f"sequence {sid!r}: feature sets have different frame counts")
    per_block = [[d[sid] for sid in common] for d in loaded]
    return common, per_block, excluded, metas


def join_sequences(per_block: list[list[np.ndarray]], scales: list[float]) -> list[np.ndarray]:
    """Frame-by-frame join of the blocks, block ``b`` multiplied by ``scales[b]``."""
    seqs = []
    for parts in zip(*per_block, strict=True):
        parts = [x * s if s != 1.0 else x for x, s in zip(parts, scales, strict=True)]
        seqs.append(parts[0] if len(parts) == 1 else np.hstack(parts))
    return seqs


def join_digest(metas: list[dict], scales: list[float],
                transforms: list[str] | None = None) -> str:
    """Digest of the blocks' parameter digests, scales and transforms.

    A lone unscaled, untransformed block keeps its own digest; without transforms (all
    ``none``) the digest is the one of earlier versions, so their stored matrices stay valid.
    """
    from srbp.dtw.transforms import is_identity

    plain = transforms is None or is_identity(transforms)
    if len(metas) == 1 and list(scales) == [1.0] and plain:
        return metas[0]["params_digest"]
    parts: list = [[m["params_digest"] for m in metas], list(scales)]
    if not plain:
        parts.append({"transforms": list(transforms)})
    blob = json.dumps(parts).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def load_blocks(
    blocks: list[list[Path]], scales: list[float] | None = None,
    transforms: list[str] | None = None,
) -> tuple[list[str], list[np.ndarray], dict[str, str], str, str]:
    """Load one or more feature sets and join them frame by frame.

    Returns ``(ids, seqs, excluded, feature_set, params_digest)``: the ids present in every
    block (sorted), their ``(T_i, K_1 + K_2 + ...)`` float64 sequences (block ``b`` passed
    through ``transforms[b]`` (:mod:`srbp.dtw.transforms`, default ``none``), then multiplied
    by ``scales[b]``), the excluded ids with reasons, the joined name (``"rp+srbp_limb"``) and
    a digest of the blocks' digests, scales and transforms.
    """
    from srbp.dtw.transforms import apply_transforms, check_transforms
    from srbp.errors import DTWInputError

    scales = list(scales) if scales else [1.0] * len(blocks)
    if len(scales) != len(blocks):
        raise DTWInputError(f"{len(scales)} --scales for {len(blocks)} --features blocks")
    transforms = check_transforms(transforms, len(blocks))
    common, per_block, excluded, metas = load_block_arrays(blocks)
    names = [m["feature_set"] for m in metas]
    per_block = apply_transforms(per_block, transforms, names, common)
    seqs = join_sequences(per_block, scales)
    return common, seqs, excluded, "+".join(names), join_digest(metas, scales, transforms)


def block_columns(blocks: list[list[Path]]) -> list[list[str]]:
    """The feature column names of each block (from the first file's Parquet schema; every
    file of a block has the same columns, checked when the values are loaded)."""
    import pyarrow.parquet as pq

    from srbp.errors import DTWInputError

    out = []
    for block in blocks:
        if not block:
            raise DTWInputError("a --features block names no file")
        names = pq.read_schema(block[0]).names
        out.append([c for c in names if c not in ("sequence_id", "frame")])
    return out


def people_arguments(blocks: list[list[Path]], people: str | list[list[str]] | None):
    """``(perms, key)`` of ``--people`` for these feature blocks (:func:`srbp.dtw.people
    .people_protocol`); ``(None, None)`` in file order. A column whose counterpart with the
    people permuted is missing stops with one line naming it and the file."""
    from srbp.dtw.people import people_protocol
    from srbp.errors import DTWInputError

    if people in (None, "ordered"):
        return None, None
    cols = block_columns(blocks)
    try:
        return people_protocol(cols, people)
    except DTWInputError as exc:
        raise DTWInputError(f"{blocks[0][0]}: {exc}") from None


def refresh_cache(matrix: Path, cache: Path) -> None:
    """Make ``cache`` a hard-linked copy of the finished matrix folder ``matrix``."""
    from srbp.io.atomic import link_tree

    link_tree(matrix, cache)


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def _people_type(text: str):
    from srbp.dtw.people import parse_people_option
    from srbp.errors import DTWInputError

    try:
        return parse_people_option(text)
    except DTWInputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def tile_size(text: str) -> int | str:
    """argparse type of ``--tile-size``: ``auto`` or an integer >= 1."""
    return "auto" if text == "auto" else positive_int(text)


def add_common_arguments(p: argparse.ArgumentParser, what: str = "matrix dataset") -> None:
    """The options ``srbp dtw`` and ``srbp dtw-folds`` share (features, window, threads, ...)."""
    p.add_argument(
        "--features",
        nargs="+",
        action="append",
        required=True,
        type=Path,
        help="feature Parquet files of one feature set (one per capture group); repeat the "
        "option to join several feature sets frame by frame",
    )
    p.add_argument("--name", default=None, help="name of the (joined) representation")
    p.add_argument("--out", required=True, type=Path, help=f"{what} directory to write")
    p.add_argument(
        "--window",
        type=positive_int,
        default=None,
        help="Sakoe-Chiba window in frames, dtaidistance convention (1 = diagonal only; "
        "= tslearn sakoe_chiba_radius + 1); default: no band",
    )
    p.add_argument(
        "--transforms",
        nargs="+",
        default=None,
        metavar="NAME",
        help="one value transform per --features block, applied to its per-frame values "
        "before scales / weights and the join: none (default) or log1p",
    )
    p.add_argument(
        "--people",
        type=_people_type,
        default="ordered",
        metavar="ordered|unordered|A,B/C",
        help="ordered (default): people compared in file order (A with A); unordered: each "
        "distance is the minimum over the permutations of the reference's people (column "
        "permutations derived from the feature names; the winner is stored in the column "
        "`permutation`); or groups of interchangeable people, e.g. A,B/C,D",
    )
    p.add_argument("--threads", type=positive_int, default=1, help="threads (local scheduler)")
    p.add_argument("--tile-size", type=tile_size, default="auto",
                   help="sequences per tile side (one Dask task per tile), or auto (default): "
                   "one tile up to 256 sequences on one thread, else about 4 tiles per worker "
                   "thread of the local or distributed scheduler, 32..256 a side; the layout "
                   "never changes a distance")
    p.add_argument("--scheduler", default=None,
                   help="distributed scheduler address (tcp://host:8786); waits at most "
                   "SRBP_SCHEDULER_TIMEOUT (60) s for it and a worker. Default: local threads")
    p.add_argument(
        "--previous",
        type=Path,
        default=None,
        help=f"earlier {what} whose distances are reused when keyed the same",
    )
    p.add_argument("--summary", type=Path, default=None, help="also write a JSON summary here")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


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
    from srbp.cliutil import subcommand

    p = subcommand(subparsers, "dtw", "DTW distance matrix of a feature set (tiled Parquet "
                   "dataset)", __doc__)
    add_arguments(p)
    return p


def run(args: argparse.Namespace) -> int:
    """Load the features, compute (or complete) the matrix, print a JSON summary; exit code.

    With ``--cache``, the cache entry's lock is held from before it is read until its new copy
    is in place, so concurrent jobs of one matrix never read a half-replaced entry; a damaged
    entry (a listed part missing, a row count off) is not reused (logged) and is replaced.
    """
    from srbp.dtw.tiles import MatrixKey, compute_matrix_dataset
    from srbp.io.lock import exclusive

    blocks = [[Path(p) for p in block] for block in args.features]
    ids, seqs, excluded, feature_set, digest = load_blocks(blocks, args.scales, args.transforms)
    perms, people = people_arguments(blocks, args.people)
    key = MatrixKey(args.name or feature_set, digest, args.window, people=people)
    with ExitStack() as stack:
        if args.cache is not None:  # one writer of the cache at a time (others wait)
            stack.enter_context(exclusive(args.cache, wait=True, what="DTW cache entry"))
        previous = args.previous
        if args.cache is not None and previous is None and args.cache.exists():
            previous = args.cache
        res = compute_matrix_dataset(
            ids,
            seqs,
            args.out,
            key,
            tile_size=args.tile_size,
            n_jobs=args.threads,
            scheduler=args.scheduler,
            previous=previous,
            progress=not args.quiet,
            perms=perms,
            excluded=excluded,
        )
        if args.cache is not None:
            refresh_cache(res.path, args.cache)
    summary = {
        "out": str(args.out),
        **key.as_dict(),
        "transforms": args.transforms or ["none"] * len(blocks),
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
        from srbp.io.atomic import write_json_atomic

        write_json_atomic(summary, args.summary)
    print(json.dumps(summary))
    return 0
