"""DTW matrices per outer fold, with per-frame block weights fitted on the training folds only.

A representation made of several feature sets (blocks, e.g. RP 84 dims + SRBP limb 36 dims) is
joined frame by frame before DTW. Here each block ``b`` is multiplied by a weight fitted for
outer fold ``f`` on the TRAINING sequences of ``f`` only (fold not null and != ``f``)::

    weight_b = 1 / sqrt(sum over the columns of block b of their variance over all training
                        frames)            (variance with ddof = 0)

so that every block carries the same total variance (1) on the training frames. A block with a
value transform (``transforms``, :mod:`srbp.dtw.transforms`, e.g. ``log1p``) is transformed
first, and its weight is fitted on the transformed values. The full DTW
matrix of all sequences is then computed with these weights, one matrix per fold: test fold
``f`` is evaluated on ``<out>/fold<f>/`` (``srbp evaluate --fold-matrices <out>``). No
statistic sees the test fold; sequences without a fold are never used to fit.

Layout of ``<out>``::

    fold1/ ... fold<k>/   matrix datasets (srbp.dtw.store format, _manifest.json each)
    _weights.json         per fold: weights, training sequence / frame counts, digests
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq

from srbp.dtw.blocks import join_sequences, load_block_arrays, people_arguments
from srbp.dtw.tiles import MatrixKey, compute_matrix_dataset
from srbp.dtw.transforms import apply_transforms, check_transforms, is_identity
from srbp.errors import DTWInputError
from srbp.folds import TEST_FOLD, outer_folds
from srbp.io.atomic import write_text_atomic
from srbp.io.paths import recorded_one

log = logging.getLogger(__name__)

#: How the weights are defined (stored in ``_weights.json``).
WEIGHT_RULE = (
    "weight_b = 1/sqrt(sum_columns var(block b over all frames of the training sequences of "
    "the fold, ddof=0)); training = fold not null and != test fold"
)


def training_ids(ids: Sequence[str], folds: Mapping[str, Any], test_fold: int) -> list[str]:
    """The ids (in the order of ``ids``) whose fold is known and differs from ``test_fold``."""
    out = []
    for sid in ids:
        f = folds.get(sid)
        if f is None or (isinstance(f, float) and np.isnan(f)):
            continue
        if int(f) != int(test_fold):
            out.append(sid)
    return out


def block_total_variances(
    blocks_by_id: Sequence[Mapping[str, np.ndarray]], train: Sequence[str]
) -> list[float]:
    """Per block, the sum over its columns of the variance over every frame of ``train``."""
    if not train:
        raise DTWInputError("no training sequences to fit the block weights on")
    out = []
    for block in blocks_by_id:
        frames = np.concatenate([np.asarray(block[sid], dtype=np.float64) for sid in sorted(train)])
        out.append(float(frames.var(axis=0).sum()))
    return out


def fold_weights(
    blocks_by_id: Sequence[Mapping[str, np.ndarray]],
    folds: Mapping[str, Any],
    test_fold: int,
) -> list[float]:
    """One weight per block for outer fold ``test_fold``, fitted on its training sequences.

    ``blocks_by_id[b]`` maps sequence id -> ``(T, K_b)`` array of block ``b``; ``folds`` maps
    sequence id -> fold (``None`` / NaN = no fold). Training ids = ids present in every block
    whose fold is known and != ``test_fold``. ``weight_b = 1 / sqrt(total variance of block b
    over all training frames)``. Raises :class:`DTWInputError` when a block is constant.
    """
    common = sorted(set.intersection(*(set(b) for b in blocks_by_id)))
    train = training_ids(common, folds, test_fold)
    weights = []
    for b, v in enumerate(block_total_variances(blocks_by_id, train)):
        if not v > 0.0:
            raise DTWInputError(f"block {b} is constant on the training frames of fold {test_fold}")
        weights.append(1.0 / float(np.sqrt(v)))
    return weights


def read_fold_map(index_path: str | Path) -> dict[str, int | None]:
    """``sequence_id -> fold`` (``None`` when null) from the dataset index Parquet file."""
    t = pq.read_table(index_path, columns=["sequence_id", "fold"]).to_pydict()
    return {
        str(s): (None if f is None else int(f))
        for s, f in zip(t["sequence_id"], t["fold"], strict=True)
    }


def fold_digest(metas: Sequence[Mapping[str, Any]], weights: Sequence[float],
                transforms: Sequence[str] | None = None) -> str:
    """Matrix digest of a weighted join: the blocks' digests, the weights, the rule and the
    transforms (left out when all are ``none``)."""
    parts: list[Any] = [[m["params_digest"] for m in metas], [float(w) for w in weights],
                        "trainweighted-1"]
    if transforms is not None and not is_identity(transforms):
        parts.append({"transforms": list(transforms)})
    blob = json.dumps(parts).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def compute_fold_matrices(
    index_path: str | Path,
    blocks: Sequence[Sequence[str | Path]],
    out_dir: str | Path,
    threads: int = 1,
    window: int | None = None,
    tile_size: int = 256,
    name: str | None = None,
    previous: str | Path | None = None,
    progress: bool = False,
    scheduler: Any = None,
    transforms: Sequence[str] | None = None,
    people: str | Sequence[Sequence[str]] = "ordered",
) -> dict[str, Any]:
    """Write ``out_dir/fold<f>/`` (one DTW matrix dataset per outer fold) and ``_weights.json``.

    ``blocks``: one list of feature Parquet files per feature set. The folds are the distinct
    non-null folds of the index. Every matrix covers every sequence present in all blocks;
    block ``b`` is first passed through ``transforms[b]`` (:mod:`srbp.dtw.transforms`, default
    ``none``), then for fold ``f`` multiplied by :func:`fold_weights` of ``f`` (fitted on the
    transformed values). ``previous``: an
    earlier ``out_dir`` whose ``fold<f>`` matrices are reused when keyed the same (same blocks,
    weights, window). ``people``: ``unordered`` (or groups) makes every matrix the minimum over
    the permutations of the reference's people (:mod:`srbp.dtw.people`; block weights commute
    with the permutations). Returns the summary that is also written to ``_weights.json``.
    """
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    transforms = check_transforms(transforms, len(blocks))
    paths = [[Path(p) for p in b] for b in blocks]
    ids, per_block, excluded, metas = load_block_arrays(paths)
    perms, people_key = people_arguments(paths, people)
    per_block = apply_transforms(per_block, transforms, [m["feature_set"] for m in metas], ids)
    folds = read_fold_map(index_path)
    test_folds = outer_folds(folds.values())
    if len(test_folds) < 2 and test_folds != [TEST_FOLD]:
        raise DTWInputError(f"the index {index_path} has fewer than 2 folds: {test_folds}")
    feature_set = name or "+".join(m["feature_set"] for m in metas)
    out_dir.mkdir(parents=True, exist_ok=True)
    summary: dict[str, Any] = {
        "kind": "dtw_fold_weights",
        "feature_set": feature_set,
        "blocks": [m["feature_set"] for m in metas],
        "block_params_digests": [m["params_digest"] for m in metas],
        "block_columns": [int(s[0].shape[1]) if s else 0 for s in per_block],
        "transforms": list(transforms),
        "rule": WEIGHT_RULE,
        "index": recorded_one(index_path, [out_dir / "_weights.json"]),
        "window": window,
        **({"people": people_key} if people_key else {}),
        "sequences": len(ids),
        "sequences_not_in_index": sum(1 for s in ids if s not in folds),
        "excluded": excluded,
        "folds": {},
    }
    joined = _JoinedBlocks(ids, per_block, metas, transforms, folds, excluded)
    for f in test_folds:
        prev = Path(previous) / f"fold{f}" if previous is not None else None
        if prev is not None and not (prev / "_manifest.json").exists():
            prev = None
        key_args = {"feature_set": feature_set, "window": window, "people": people_key}
        summary["folds"][str(f)] = _fold_matrix(
            joined, f, out_dir / f"fold{f}", key_args, perms, tile_size=tile_size,
            n_jobs=threads, scheduler=scheduler, previous=prev, progress=progress)
    # (no timings in _weights.json, an output: they are in the log and Snakemake's benchmark)
    log.info("fold matrices in %.1f s", time.perf_counter() - t0)
    write_text_atomic(json.dumps(summary, indent=2) + "\n", out_dir / "_weights.json")
    return summary


@dataclass(frozen=True)
class _JoinedBlocks:
    """The loaded, transformed blocks of :func:`compute_fold_matrices`: ``per_block[b][i]``
    the ``(T_i, K_b)`` values of ``ids[i]``, each block's metadata, the fold map."""

    ids: list[str]
    per_block: list[list[np.ndarray]]
    metas: list[dict]
    transforms: list[str]
    folds: dict[str, int | None]
    excluded: dict[str, str]

    def by_id(self) -> list[dict[str, np.ndarray]]:
        """Per block, sequence id -> values."""
        return [dict(zip(self.ids, seqs, strict=True)) for seqs in self.per_block]


def _fold_matrix(joined: _JoinedBlocks, f: int, out: Path, key_args: dict[str, Any],
                 perms: np.ndarray | None, **compute: Any) -> dict[str, Any]:
    """Fit fold ``f``'s block weights, compute its matrix into ``out`` (``compute``: the
    options of :func:`srbp.dtw.tiles.compute_matrix_dataset`); its ``_weights.json`` entry."""
    blocks_by_id = joined.by_id()
    train = training_ids(joined.ids, joined.folds, f)
    variances = block_total_variances(blocks_by_id, train)
    weights = fold_weights(blocks_by_id, joined.folds, f)
    key = MatrixKey(key_args["feature_set"], fold_digest(joined.metas, weights,
                                                         joined.transforms),
                    key_args["window"], people=key_args["people"])
    res = compute_matrix_dataset(joined.ids, join_sequences(joined.per_block, weights), out,
                                 key, perms=perms, excluded=joined.excluded, **compute)
    log.info("fold %d: weights %s, %d training sequences, %.1f s", f, weights, len(train),
             res.seconds)
    return {
        "matrix": f"fold{f}",
        "weights": weights,
        "n_train_sequences": len(train),
        "n_train_frames": int(sum(len(blocks_by_id[0][s]) for s in train)),
        "block_total_variance_train": variances,
        "params_digest": key.params_digest,
        "evaluations": res.evaluations,
        "pairs_reused": res.pairs_reused,
    }


def read_weights(out_dir: str | Path) -> dict[str, Any]:
    """The ``_weights.json`` of a :func:`compute_fold_matrices` output directory."""
    return json.loads((Path(out_dir) / "_weights.json").read_text())
