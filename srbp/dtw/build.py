"""One DTW matrix of a representation, from its feature files to a tiled Parquet dataset.

:func:`build_matrix` is what ``srbp dtw`` runs: load and join the feature blocks
(:mod:`srbp.dtw.blocks`), compute (or complete) the matrix (:func:`srbp.dtw.tiles.
compute_matrix_dataset`), keep a hard-linked copy in a cache folder, and return (and
optionally write) the JSON summary.

With ``cache``, the cache entry's lock is held from before it is read until its new copy is
in place, so concurrent jobs of one matrix never read a half-replaced entry; a damaged entry
(a listed part missing, a row count off) is not reused (logged) and is replaced.
"""

from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path
from typing import Any

from srbp.dtw.blocks import load_blocks, people_arguments
from srbp.dtw.tiles import MatrixKey, compute_matrix_dataset
from srbp.io.atomic import link_tree, write_json_atomic
from srbp.io.lock import exclusive


def build_matrix(
    features: list[list[Path]],
    out: Path,
    name: str | None = None,
    scales: list[float] | None = None,
    transforms: list[str] | None = None,
    people: str | list[list[str]] | None = "ordered",
    window: int | None = None,
    threads: int = 1,
    tile_size: int | str = "auto",
    scheduler: str | None = None,
    previous: Path | None = None,
    cache: Path | None = None,
    progress: bool = True,
    summary_path: Path | None = None,
) -> dict[str, Any]:
    """Compute (or complete) the matrix of the joined ``features`` blocks into ``out``.

    The options are those of ``srbp dtw`` (:mod:`srbp.dtw.command`); ``cache``: a folder
    keeping a reusable copy (hard links) of the finished matrix, reused as ``previous`` when
    none is given. Returns the summary (sequences, excluded ones, work counts, seconds), also
    written to ``summary_path`` when given.
    """
    blocks = [[Path(p) for p in block] for block in features]
    ids, seqs, excluded, feature_set, digest = load_blocks(blocks, scales, transforms)
    perms, people_key = people_arguments(blocks, people)
    key = MatrixKey(name or feature_set, digest, window, people=people_key)
    with ExitStack() as stack:
        if cache is not None:  # one writer of the cache at a time (others wait)
            stack.enter_context(exclusive(cache, wait=True, what="DTW cache entry"))
        if cache is not None and previous is None and cache.exists():
            previous = cache
        res = compute_matrix_dataset(ids, seqs, out, key, tile_size=tile_size, n_jobs=threads,
                                     scheduler=scheduler, previous=previous,
                                     progress=progress, perms=perms, excluded=excluded)
        if cache is not None:
            link_tree(res.path, cache)
    summary = {
        "out": str(out),
        **key.as_dict(),
        "transforms": transforms or ["none"] * len(blocks),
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
    if summary_path:
        write_json_atomic(summary, summary_path)
    return summary
