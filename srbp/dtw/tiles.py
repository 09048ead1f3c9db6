"""Tiled, incremental DTW matrices on Dask, written to a Parquet dataset as tiles complete.

The N sequences (sorted by id) are cut into blocks of ``tile_size``; each tile (block I x
block J, I <= J) is one Dask task that computes its distances with the single-thread kernel and
writes its part file atomically, so memory is bounded by the tile size, not by N.  Tiles are
built in ``<out>.partial/`` (an interrupted run resumes there: a tile whose file exists with
the digest sealed beside it when it was written is not recomputed; another is, with one log
line) and the directory is moved to ``<out>`` when the manifest is written.

Concurrent writers: a process holds the lock of ``<out>`` (:func:`srbp.io.lock.exclusive`,
the file ``.<name>.lock`` beside it) from before it touches ``<out>.partial/`` until ``<out>``
is in place, so a second writer of the same matrix waits, then builds its own complete
matrix; the manifest is written only after every part it lists has been checked to be present
with the row count it records (N^2 rows in all).

Incremental reuse: with ``previous`` (a complete matrix dataset) whose ``feature_set``,
``params_digest``, ``dtw_code_version`` and ``window`` equal the current ones, distances among
sequence ids present in both are copied, and only pairs involving a new id are computed
(k new ids on N kept ones: ``k * N + k * (k - 1) / 2`` DTW evaluations).

People unordered (``perms``, :mod:`srbp.dtw.people`): every distance is the minimum over the
column permutations that exchange the reference's people, the winning permutation is stored
beside it (column ``permutation``), and the key carries the protocol (``people``: the
description, the persons and the permutations), so stored distances are reused only under the
same protocol. Without ``perms`` nothing changes (same key, same files).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import sys
import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import dask
import numpy as np
from dask.callbacks import Callback
from threadpoolctl import threadpool_limits

from srbp.dtw.kernel import DTW_CODE_VERSION
from srbp.dtw.matrix import (
    GRID_SEQUENCES,
    DTWStats,
    Packed,
    compute_pairs,
    compute_pairs_perm,
    pack,
    validate_window,
)
from srbp.dtw.people import inverse_indices
from srbp.dtw.store import (
    FORMAT,
    compact_parts,
    drop_seals,
    filter_part,
    part_digests,
    part_files,
    part_rows,
    read_manifest,
    seal_part,
    sealed_part_ok,
    tile_table,
    verify_matrix,
    write_manifest,
    write_part,
)
from srbp.errors import DTWInputError
from srbp.io.atomic import replace_dir
from srbp.io.lock import exclusive
from srbp.parallel import connect, describe_client, local_get

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class MatrixKey:
    """What stored distances are keyed by (besides the sequence ids)."""

    feature_set: str
    params_digest: str
    window: int | None = None
    dtw_code_version: str = DTW_CODE_VERSION
    #: ``None``: people in file order (no ``people`` entry in the key); else JSON-able
    #: ``{"people": "unordered" or groups, "persons": [...], "permutations": [[...], ...]}``
    people: dict[str, Any] | None = field(default=None, hash=False)

    def as_dict(self) -> dict[str, Any]:
        """JSON-able form, as stored in the schema metadata."""
        out: dict[str, Any] = {
            "feature_set": self.feature_set,
            "params_digest": self.params_digest,
            "window": self.window,
            "dtw_code_version": self.dtw_code_version,
        }
        if self.people is not None:
            out["people"] = self.people
        return out


@dataclass
class MatrixResult:
    """Outcome of :func:`compute_matrix_dataset`."""

    path: Path
    ids: list[str]
    evaluations: int = 0
    pairs_computed: int = 0
    pairs_reused: int = 0
    tiles_total: int = 0
    tiles_resumed: int = 0
    cells: int = 0
    exact_cells: int = 0
    seconds: float = 0.0
    reuse_note: str = ""
    tile_seconds: list[float] = field(default_factory=list)
    compacted: bool = False  # the part files were merged into one
    tile_size: int = 0  # the tile side used (sequences)


@dataclass(frozen=True)
class _Tile:
    rows: np.ndarray  # indices into the id list
    cols: np.ndarray
    symmetric: bool  # rows is cols (a diagonal tile)

    def n_pairs(self) -> int:
        n = len(self.rows)
        return n * (n - 1) // 2 if self.symmetric else n * len(self.cols)


def _chunks(idx: np.ndarray, size: int) -> list[np.ndarray]:
    return [idx[s : s + size] for s in range(0, len(idx), size)]


def plan_tiles(n_old: int, n_new: int, tile_size: int) -> list[_Tile]:
    """Tiles covering all pairs that involve a new sequence.

    Indices ``0..n_old-1`` are reused (their mutual distances are known), ``n_old..`` are new.
    """
    old = _chunks(np.arange(n_old), tile_size)
    new = _chunks(np.arange(n_old, n_old + n_new), tile_size)
    tiles = []
    for a, wa in enumerate(new):
        for wb in new[a:]:
            tiles.append(_Tile(wa, wb, wb is wa))
        for oj in old:
            tiles.append(_Tile(wa, oj, False))
    return tiles


#: Bounds of an automatic tile side (sequences): below the minimum a tile's Dask task and
#: Parquet file cost more than its distances; the maximum bounds a task's memory. Automatic
#: sides are multiples of :data:`srbp.dtw.matrix.GRID_SEQUENCES` (32), which keeps every
#: distance bit-identical whatever the layout.
AUTO_TILE_MIN = GRID_SEQUENCES
AUTO_TILE_MAX = 256
#: Tiles per worker thread an automatic layout aims for (several, so that tiles of unequal
#: cost still balance across the workers).
AUTO_TILES_PER_WORKER = 4


def auto_tile_size(n_sequences: int, workers: int) -> int:
    """Tile side for ``n_sequences`` on ``workers`` worker threads (``dtw.tile_size: auto``).

    One worker: :data:`AUTO_TILE_MAX` (one tile up to 256 sequences: no parallelism to gain,
    least overhead). More: the largest multiple of 32 in 32..256 whose ``b (b + 1) / 2`` tiles
    (``b`` blocks) give every worker :data:`AUTO_TILES_PER_WORKER` tiles, or 32 if none does;
    so a 282-sequence matrix runs as 3 tasks on one thread, 15 on 2 and 45 on 8. The layout
    never changes a distance (see :data:`srbp.dtw.matrix.GRID_SEQUENCES`).
    """
    workers = max(1, int(workers))
    if workers == 1 or n_sequences < 1:
        return AUTO_TILE_MAX
    want = AUTO_TILES_PER_WORKER * workers
    for side in range(AUTO_TILE_MAX, AUTO_TILE_MIN - 1, -GRID_SEQUENCES):
        blocks = -(-n_sequences // side)
        if blocks * (blocks + 1) // 2 >= want:
            return side
    return AUTO_TILE_MIN


def _tile_name(key: MatrixKey, q_ids: Sequence[str], r_ids: Sequence[str]) -> str:
    h = hashlib.sha256(json.dumps([key.as_dict(), list(q_ids), list(r_ids)]).encode())
    return f"tile-{h.hexdigest()[:20]}.parquet"


def compute_tile(
    q_data: tuple[np.ndarray, np.ndarray, list[str]],
    r_data: tuple[np.ndarray, np.ndarray, list[str]] | None,
    window: int | None,
    meta: dict[str, Any],
    path: str,
    n_jobs: int = 1,
    limit_blas: bool = True,
    perms: np.ndarray | None = None,
    center: np.ndarray | None = None,
) -> dict[str, Any]:
    """Compute one tile and write its part file atomically; returns its work counts.

    ``q_data`` / ``r_data`` are ``(frames (F, d), offsets (n + 1,), ids)``; ``r_data=None``
    means a diagonal tile (all pairs within ``q_data``); ``perms`` (P, d) column permutations
    for people unordered (the table then has the column ``permutation``). ``center`` (d,): the
    frame mean of the whole matrix, which every tile's Gram product is centred on (people
    unordered: averaged over the permutations' orbits of columns), so that no distance depends
    on which tile computed it. Runs in a Dask worker.
    """
    t0 = time.perf_counter()
    q = pack_from(q_data)
    symmetric = r_data is None
    r = q if symmetric else pack_from(r_data)
    stats = DTWStats()
    r_ids = q_data[2] if symmetric else r_data[2]
    if perms is None:
        D = compute_pairs(q, r, symmetric, window, n_jobs=n_jobs, stats=stats,
                          limit_blas=limit_blas, center=center)
        table = tile_table(q_data[2], r_ids, D, both_orientations=not symmetric)
    else:
        D, W = compute_pairs_perm(q, r, symmetric, window, perms, n_jobs=n_jobs, stats=stats,
                                  limit_blas=limit_blas, center=center)
        table = tile_table(q_data[2], r_ids, D, both_orientations=not symmetric, W=W,
                           inverse=inverse_indices(perms))
    shape = {"rows": len(q_data[2]), "cols": len(r_ids), "diagonal": symmetric}
    tile_meta = {**meta, "tile": shape}
    write_part(table, Path(path), tile_meta)
    seal_part(path)
    return {
        "path": path,
        "evaluations": stats.evaluations,
        "cells": stats.cells,
        "exact_cells": stats.exact_cells,
        "seconds": time.perf_counter() - t0,
    }


def pack_from(data: tuple[np.ndarray, np.ndarray, list[str]]) -> Packed:
    """Rebuild a :class:`~srbp.dtw.matrix.Packed` from ``(frames, offsets, ids)``."""
    return Packed(data[0], data[1])


def _block_data(packed: Packed, sel: np.ndarray, ids: Sequence[str]):
    """``(frames, offsets, ids)`` of the sequences ``sel``: a view of ``packed.frames`` when
    ``sel`` is a run of consecutive indices (every block :func:`plan_tiles` makes), so the
    blocks of a matrix add no copy of its frames; else a copy."""
    lengths = packed.lengths()[sel]
    offsets = np.zeros(len(sel) + 1, dtype=np.int64)
    np.cumsum(lengths, out=offsets[1:])
    if len(sel) and np.array_equal(sel, np.arange(sel[0], sel[0] + len(sel))):
        start = packed.offsets[sel[0]]
        frames = packed.frames[start : start + offsets[-1]]
    else:
        frames = np.concatenate(
            [packed.frames[packed.offsets[s] : packed.offsets[s + 1]] for s in sel])
    return frames, offsets, [ids[s] for s in sel]


def _reusable(previous: Path | None, key: MatrixKey, ids: Sequence[str]) -> tuple[list[str], str]:
    """Ids whose mutual distances can be taken from ``previous``, and why (not)."""
    if previous is None:
        return [], "no previous matrix"
    try:
        man = read_manifest(previous)
    except FileNotFoundError as e:
        return [], f"previous matrix unusable: {e}"
    damage = verify_matrix(previous)
    if damage is not None:
        log.warning("%s: repaired: stored matrix is damaged (%s): not reused, its pairs "
                    "are recomputed", previous, damage)
        return [], f"stored matrix damaged ({damage}), recomputed"
    if man.get("key") != key.as_dict():
        return [], f"previous matrix has a different key {man.get('key')} (now {key.as_dict()})"
    cur = set(ids)
    keep = [i for i in man["ids"] if i in cur]
    return keep, f"reusing {len(keep)} of {len(man['ids'])} stored sequences"


class _Progress:
    """Prints tiles done / total and pairs per second to stderr."""

    def __init__(self, total_tiles: int, total_pairs: int, enabled: bool) -> None:
        self.total_tiles, self.total_pairs, self.enabled = total_tiles, total_pairs, enabled
        self.tiles = self.pairs = 0
        self.t0 = time.perf_counter()

    def done(self, pairs: int) -> None:
        self.tiles += 1
        self.pairs += pairs
        if self.enabled:
            rate = self.pairs / max(time.perf_counter() - self.t0, 1e-9)
            print(
                f"dtw: tiles {self.tiles}/{self.total_tiles}, pairs {self.pairs}/"
                f"{self.total_pairs}, {rate:,.0f} pairs/s",
                file=sys.stderr,
                flush=True,
            )


class _TileCallback(Callback):
    def __init__(self, on_tile: Callable[[dict[str, Any]], None]) -> None:
        super().__init__()
        self.on_tile = on_tile

    def _posttask(self, key, result, dsk, state, id) -> None:
        name = key[0] if isinstance(key, tuple) else key
        if isinstance(name, str) and name.startswith("dtw-tile-"):
            self.on_tile(result)


def compute_matrix_dataset(
    ids: Sequence[str],
    seqs: Sequence[np.ndarray],
    out: str | Path,
    key: MatrixKey,
    tile_size: int | str = 256,
    n_jobs: int = 1,
    scheduler: Any = None,
    previous: str | Path | None = None,
    progress: bool = True,
    max_parts: int = 64,
    perms: np.ndarray | None = None,
    excluded: dict[str, str] | None = None,
) -> MatrixResult:
    """Compute (or complete) the DTW matrix of ``seqs`` into the dataset directory ``out``.

    Parameters
    ----------
    ids, seqs : unique sequence ids and their (T_i, d) float64 arrays (no NaN).
    out : target directory (replaced when complete; see :mod:`srbp.dtw.store`).
    key : feature set, parameter digest and window the distances are keyed by.
    tile_size : sequences per tile side, or ``"auto"`` (:func:`auto_tile_size`: from the number
        of sequences and of worker threads); memory per task ~ tile_size^2 distances plus the
        frames of two tiles. Any multiple of 32 (and ``"auto"``) gives the same bits; other
        sides may change distances in the last bit (BLAS results depend on product shapes).
    n_jobs : threads of the local threaded scheduler (ignored with ``scheduler``).
    scheduler : ``None`` for the local threaded scheduler, a ``distributed`` scheduler address
        (str; waited for at most :func:`srbp.parallel.scheduler_timeout`, with a worker) or a
        ``distributed.Client``.
    previous : an earlier complete dataset whose distances are reused when keyed the same.
    progress : print progress to stderr (with the scheduler used).
    max_parts : when the matrix would have more part files than this (after many incremental
        runs), they are merged into one (:func:`srbp.dtw.store.compact_parts`).
    perms : people unordered: ``(P, d)`` column permutations (row 0 the identity, the rows a
        group: :func:`srbp.dtw.people.representation_permutations`); ``key.people`` must then
        describe them.
    excluded : sequences left out of the matrix (id -> reason), recorded in its manifest so
        that the evaluations can name them.

    Holds the lock of ``out`` throughout (another writer of ``out`` waits).
    """
    out = Path(out).absolute()
    with exclusive(out, wait=True, what="DTW matrix"):
        if scheduler is None:
            return _compute_matrix_dataset(ids, seqs, out, key, tile_size, n_jobs, None,
                                           previous, progress, max_parts, perms, excluded or {})
        own = isinstance(scheduler, str)
        client = connect(scheduler) if own else scheduler
        try:
            return _compute_matrix_dataset(ids, seqs, out, key, tile_size, n_jobs, client,
                                           previous, progress, max_parts, perms, excluded or {})
        finally:
            if own:
                client.close()


def _compute_matrix_dataset(
    ids: Sequence[str],
    seqs: Sequence[np.ndarray],
    out: Path,
    key: MatrixKey,
    tile_size: int | str,
    n_jobs: int,
    client: Any,
    previous: str | Path | None,
    progress: bool,
    max_parts: int,
    perms: np.ndarray | None,
    excluded: dict[str, str],
) -> MatrixResult:
    """:func:`compute_matrix_dataset` with its ``distributed`` client (``None``: local), once
    the lock of ``out`` is held: reuse the previous matrix's parts, compute the missing tiles,
    then write the manifest and move the matrix into place."""
    t_start = time.perf_counter()
    window = validate_window(key.window) or None
    if (perms is None) != (key.people is None):
        raise DTWInputError("perms and key.people go together (people unordered)")
    if tile_size != "auto" and int(tile_size) < 1:
        raise DTWInputError(f"tile_size must be >= 1 or 'auto', got {tile_size}")
    if len(set(ids)) != len(ids) or len(ids) != len(seqs):
        raise DTWInputError("ids must be unique and match seqs one to one")
    # absolute: tasks may run in worker processes with another working directory
    staging = out.with_name(out.name + ".partial")
    staging.mkdir(parents=True, exist_ok=True)
    meta = {"kind": "dtw_distance_matrix", **key.as_dict(), "layout": "long, both halves"}
    if client is None:
        workers, where = n_jobs, f"local threads x{n_jobs}"
    else:
        workers, where = sum(client.nthreads().values()), describe_client(client)
    prev_path = Path(previous).absolute() if previous is not None else None
    reuse_ids, note = _reusable(prev_path, key, ids)
    reuse_set = set(reuse_ids)
    order = sorted(reuse_set) + sorted(i for i in ids if i not in reuse_set)
    pos = {s: k for k, s in enumerate(ids)}
    packed = pack([seqs[pos[s]] for s in order])
    # one centre for every tile: the tile layout (tile_size, workers) never changes a distance
    center = packed.frames.mean(axis=0) if len(order) else None
    result = MatrixResult(path=out, ids=sorted(ids), reuse_note=note)
    parts: list[str] = []
    if reuse_ids:
        assert prev_path is not None
        parts += _reuse_parts(prev_path, reuse_set, staging, meta)
        n = len(reuse_ids)
        result.pairs_reused = n * (n - 1) // 2
    if tile_size == "auto":
        tile_size = auto_tile_size(len(order), workers)
    result.tile_size = int(tile_size)
    tiles = plan_tiles(len(reuse_ids), len(order) - len(reuse_ids), int(tile_size))
    result.tiles_total = len(tiles)
    todo = []
    for t in tiles:
        name = _tile_name(key, [order[i] for i in t.rows], [order[i] for i in t.cols])
        parts.append(name)
        if sealed_part_ok(staging / name):
            result.tiles_resumed += 1
            continue
        todo.append((t, name))
    total_pairs = sum(t.n_pairs() for t, _ in todo)
    if progress:
        print(
            f"dtw: {len(ids)} sequences, {note}; {len(todo)} tiles of {tile_size} to compute "
            f"({result.tiles_resumed} resumed), {total_pairs} pairs, on {where}",
            file=sys.stderr,
        )
    if todo:
        _run_tiles(todo, _TileInputs(packed, order, window, meta, perms, center), staging,
                   result, _Progress(len(todo), total_pairs, progress), client, n_jobs)
    result.pairs_computed = total_pairs
    _finish(staging, parts, out, key, ids, excluded, max_parts, meta, result)
    result.seconds = time.perf_counter() - t_start
    return result


def _reuse_parts(prev_path: Path, reuse_set: set[str], staging: Path,
                 meta: dict[str, Any]) -> list[str]:
    """Copy the part files of the previous matrix ``prev_path`` into ``staging`` (filtered to
    the pairs among ``reuse_set`` when sequences were dropped); their names."""
    man = read_manifest(prev_path)
    dropped = set(man["ids"]) - reuse_set
    parts = []
    for f in part_files(prev_path):
        name = (
            "reused-"
            + hashlib.sha256(json.dumps([f.name, sorted(dropped)]).encode()).hexdigest()[:20]
            + ".parquet"
        )
        target = staging / name
        if not sealed_part_ok(target):
            if dropped:
                t = filter_part(f, reuse_set)
                write_part(t, target, {**meta, "reused_from": f.name})
            else:
                tmp = staging / f".{name}.tmp"
                shutil.copyfile(f, tmp)
                os.replace(tmp, target)
            seal_part(target)
        parts.append(name)
    return parts


@dataclass(frozen=True)
class _TileInputs:
    """What every tile task of one matrix needs: the packed sequences in matrix order, the
    window, the part files' metadata, the permutations and the matrix's frame mean."""

    packed: Packed
    order: list[str]
    window: int | None
    meta: dict[str, Any]
    perms: np.ndarray | None
    center: np.ndarray | None


def _run_tiles(todo: list[tuple[_Tile, str]], inputs: _TileInputs, staging: Path,
               result: MatrixResult, prog: _Progress, client: Any, n_jobs: int) -> None:
    """Compute the tiles ``todo`` (tile, part file name) into ``staging`` on the local
    threaded scheduler or ``client``, adding their work counts to ``result``."""
    blocks: dict[tuple[int, int], Any] = {}
    distributed = client is not None

    def block(sel: np.ndarray) -> Any:
        """One block's data, once: on a cluster scattered to the workers (a future: the
        graph sent to the scheduler stays small whatever N), else a node of the graph."""
        k = (int(sel[0]), len(sel))
        if k not in blocks:
            data = _block_data(inputs.packed, sel, inputs.order)
            if distributed:
                blocks[k] = client.scatter([data], hash=False)[0]
            else:
                name = "dtw-data-" + dask.base.tokenize(data)
                blocks[k] = dask.delayed(data, name=name, traverse=False)
        return blocks[k]

    def on_tile(res: dict[str, Any]) -> None:
        result.evaluations += res["evaluations"]
        result.cells += res["cells"]
        result.exact_cells += res["exact_cells"]
        result.tile_seconds.append(res["seconds"])
        prog.done(res["evaluations"])

    # unique per call: jobs sharing one distributed cluster must never share a task key
    # (the scheduler would hand one job's tile to the other, whose file is never written)
    run = uuid.uuid4().hex
    inner = 1 if distributed else max(1, n_jobs // len(todo))
    tasks = [
        dask.delayed(compute_tile, pure=False)(
            block(t.rows), None if t.symmetric else block(t.cols), inputs.window, inputs.meta,
            str(staging / name), inner, distributed, inputs.perms, inputs.center,
            dask_key_name=f"dtw-tile-{k}-{run}",
        )
        for k, (t, name) in enumerate(todo)
    ]  # fmt: skip
    if distributed:
        _run_distributed(tasks, client, on_tile)
    else:
        with threadpool_limits(limits=1, user_api="blas"), _TileCallback(on_tile):
            dask.compute(*tasks, scheduler=local_get("threads"),
                         num_workers=min(n_jobs, len(todo)))


def _finish(staging: Path, parts: list[str], out: Path, key: MatrixKey, ids: Sequence[str],
            excluded: dict[str, str], max_parts: int, meta: dict[str, Any],
            result: MatrixResult) -> None:
    """Merge the parts when too many, check that every part is present with N^2 rows in all,
    drop stale parts, write the manifest and move ``staging`` to ``out``."""
    if len(parts) > max_parts:
        digest = hashlib.sha256(json.dumps(sorted(parts)).encode()).hexdigest()[:20]
        parts = [compact_parts(staging, sorted(parts), f"compacted-{digest}.parquet", meta)]
        result.compacted = True
    missing = [p for p in parts if not (staging / p).is_file()]
    if missing:  # cannot happen under the lock; never mark an incomplete matrix complete
        raise RuntimeError(f"{staging}: {len(missing)} parts vanished, e.g. {missing[0]}")
    rows = part_rows(staging, parts)
    n = len(ids)
    if sum(rows.values()) != n * n:
        raise RuntimeError(f"{staging}: parts hold {sum(rows.values())} rows, expected {n * n}")
    wanted = set(parts)
    for f in staging.glob("*.parquet"):  # stale parts of another plan
        if f.name not in wanted:
            f.unlink()
    write_manifest(
        staging,
        {
            "format": FORMAT,
            "key": key.as_dict(),
            "ids": sorted(ids),
            "parts": sorted(parts),
            "part_rows": rows,
            "part_sha256": part_digests(staging, parts),
            "n_rows": n * n,
            "excluded": dict(sorted(excluded.items())),
            "layout": "long, both halves, zero diagonal",
        },
    )
    drop_seals(staging)
    _swap_into_place(staging, out)


def _run_distributed(tasks: list, client: Any, on_tile: Callable[[dict], None]) -> None:
    from distributed import as_completed

    futures = client.compute(tasks)
    for fut in as_completed(futures):
        on_tile(fut.result())


def _swap_into_place(staging: Path, out: Path) -> None:
    """Move the finished staging directory to ``out`` (replacing an older one whole)."""
    replace_dir(staging, out)
