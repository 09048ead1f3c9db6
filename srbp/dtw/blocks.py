"""Feature blocks for DTW: load one or more feature sets, join them frame by frame, digest.

A *block* is one feature set's Parquet files (one per capture group). :func:`load_blocks`
loads several blocks, keeps the sequences present in every one, passes each block through its
value transform (:mod:`srbp.dtw.transforms`), multiplies it by its scale and joins the blocks
column-wise (:func:`join_sequences`); :func:`join_digest` is the parameter digest the joined
matrix is keyed by; :func:`people_arguments` the column permutations of ``--people``.
Used by ``srbp dtw`` (:mod:`srbp.dtw.build`), ``srbp dtw-folds`` (:mod:`srbp.dtw.foldwise`)
and the query engine (:mod:`srbp.query.engine`).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from srbp.dtw.people import people_protocol
from srbp.dtw.store import feature_metadata, load_feature_sequences
from srbp.dtw.transforms import apply_transforms, check_transforms, is_identity
from srbp.errors import DTWInputError


def load_block_arrays(
    blocks: list[list[Path]],
) -> tuple[list[str], list[list[np.ndarray]], dict[str, str], list[dict]]:
    """Load one or more feature sets, unjoined.

    Returns ``(ids, per_block, excluded, metas)``: the ids present in every block (sorted),
    ``per_block[b][i]`` the ``(T_i, K_b)`` float64 sequence of ``ids[i]`` in block ``b`` (equal
    frame counts across blocks are checked), the excluded ids with reasons, and each block's
    feature metadata (``feature_set``, ``params_digest``, ...).
    """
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

    A lone unscaled, untransformed block keeps its own digest; transforms that are all
    ``none`` are left out of the digest (the digest of the plain join).
    """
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
    if people in (None, "ordered"):
        return None, None
    cols = block_columns(blocks)
    try:
        return people_protocol(cols, people)
    except DTWInputError as exc:
        raise DTWInputError(f"{blocks[0][0]}: {exc}") from None
