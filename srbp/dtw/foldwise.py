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
from pathlib import Path
from typing import Any

import numpy as np

from srbp.errors import DTWInputError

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
    import pyarrow.parquet as pq

    t = pq.read_table(index_path, columns=["sequence_id", "fold"]).to_pydict()
    return {
        str(s): (None if f is None else int(f))
        for s, f in zip(t["sequence_id"], t["fold"], strict=True)
    }


def fold_digest(metas: Sequence[Mapping[str, Any]], weights: Sequence[float],
                transforms: Sequence[str] | None = None) -> str:
    """Matrix digest of a weighted join: the blocks' digests, the weights, the rule and the
    transforms (left out when all are ``none``, so that earlier digests stay valid)."""
    from srbp.dtw.transforms import is_identity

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
    from srbp.dtw.command import join_sequences, load_block_arrays, people_arguments
    from srbp.dtw.tiles import MatrixKey, compute_matrix_dataset
    from srbp.dtw.transforms import apply_transforms, check_transforms
    from srbp.io.atomic import write_text_atomic
    from srbp.io.paths import recorded_one

    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    transforms = check_transforms(transforms, len(blocks))
    paths = [[Path(p) for p in b] for b in blocks]
    ids, per_block, excluded, metas = load_block_arrays(paths)
    perms, people_key = people_arguments(paths, people)
    per_block = apply_transforms(per_block, transforms, [m["feature_set"] for m in metas], ids)
    folds = read_fold_map(index_path)
    test_folds = sorted({f for f in folds.values() if f is not None})
    if len(test_folds) < 2:
        raise DTWInputError(f"the index {index_path} has fewer than 2 folds: {test_folds}")
    blocks_by_id = [dict(zip(ids, seqs, strict=True)) for seqs in per_block]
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
    for f in test_folds:
        train = training_ids(ids, folds, f)
        variances = block_total_variances(blocks_by_id, train)
        weights = fold_weights(blocks_by_id, folds, f)
        key = MatrixKey(feature_set, fold_digest(metas, weights, transforms), window,
                        people=people_key)
        prev = Path(previous) / f"fold{f}" if previous is not None else None
        if prev is not None and not (prev / "_manifest.json").exists():
            prev = None
        res = compute_matrix_dataset(
            ids,
            join_sequences(per_block, weights),
            out_dir / f"fold{f}",
            key,
            tile_size=tile_size,
            n_jobs=threads,
            scheduler=scheduler,
            previous=prev,
            progress=progress,
            perms=perms,
            excluded=excluded,
        )
        log.info(
            "fold %d: weights %s, %d training sequences, %.1f s",
            f,
            weights,
            len(train),
            res.seconds,
        )
        summary["folds"][str(f)] = {
            "matrix": f"fold{f}",
            "weights": weights,
            "n_train_sequences": len(train),
            "n_train_frames": int(sum(len(blocks_by_id[0][s]) for s in train)),
            "block_total_variance_train": variances,
            "params_digest": key.params_digest,
            "evaluations": res.evaluations,
            "pairs_reused": res.pairs_reused,
        }
    # (no timings in _weights.json, an output: they are in the log and Snakemake's benchmark)
    log.info("fold matrices in %.1f s", time.perf_counter() - t0)
    write_text_atomic(json.dumps(summary, indent=2) + "\n", out_dir / "_weights.json")
    return summary


def read_weights(out_dir: str | Path) -> dict[str, Any]:
    """The ``_weights.json`` of a :func:`compute_fold_matrices` output directory."""
    return json.loads((Path(out_dir) / "_weights.json").read_text())
