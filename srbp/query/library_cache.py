"""A packed copy of a representation's library sequences, so a query process starts fast.

Reading a library from its per-group feature files costs about a second for SBU (63 Parquet
files for three feature sets); the joined sequences of one representation, packed as one
frames array and offsets, load in milliseconds. The copy lives in
``<results>/cache/query/<dataset>/<representation>.<key>.npz`` (arrays, read with
``allow_pickle=False``) and ``.json`` (ids, columns, the feature files' metadata digests),
where ``key`` hashes the representation's definition and every feature file's name, size and
modification time: a changed, added or removed feature file is a new key, so a stale copy is
never used. The ``.json`` records the SHA-256 of the ``.npz`` bytes (``npz_sha256``), checked
when the copy is read: a copy edited in place (or without the digest) is logged in one line
and rebuilt. Written atomically; a copy that cannot be read is ignored (rebuilt).
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
from pathlib import Path
from typing import Any

import numpy as np

from srbp.io.atomic import atomic_target, write_text_atomic
from srbp.io.digest import bytes_sha256

log = logging.getLogger(__name__)


def cache_key(rep_dict: dict[str, Any], files: list[list[Path]]) -> str:
    """16 hex digits over the representation and its feature files' names (feature-set folder
    and file), sizes and modification times: not their absolute paths, so a library reached
    through a second path (a bind mount, a symlink) has the same key and keeps its copy."""
    stamp = [[(f.parent.name, f.name, f.stat().st_size, f.stat().st_mtime_ns) for f in block]
             for block in files]
    blob = json.dumps([rep_dict, stamp], sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def load(folder: Path, name: str, key: str) -> tuple[dict[str, Any], dict[str, np.ndarray]
                                                      ] | None:
    """``(info, arrays)`` of a stored copy (arrays: ``frames``, ``offsets``, ``seq_min``,
    ``seq_max``), or None when absent, unreadable or not the bytes its ``.json`` records."""
    npz = folder / f"{name}.{key}.npz"
    try:
        info = json.loads((folder / f"{name}.{key}.json").read_text())
        data = npz.read_bytes()
        if not isinstance(info, dict) or info.get("npz_sha256") != bytes_sha256(data):
            log.warning("%s: repaired: query library copy does not match its recorded "
                        "digest, rebuilt", npz)
            return None
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            arrays = {k: z[k] for k in ("frames", "offsets", "seq_min", "seq_max")}
    except (OSError, ValueError, KeyError):
        return None
    n = len(info.get("ids", []))
    if (len(arrays["offsets"]) != n + 1 or arrays["offsets"][-1] != len(arrays["frames"])
            or len(arrays["seq_min"]) != n or len(arrays["seq_max"]) != n):
        return None
    return info, arrays


def store(folder: Path, name: str, key: str, info: dict[str, Any],
          arrays: dict[str, np.ndarray]) -> None:
    """Write a copy (atomically); older copies of the same representation are removed."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for old in folder.glob(f"{name}.*.*"):
            if not old.name.startswith(f"{name}.{key}."):
                old.unlink(missing_ok=True)
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        with atomic_target(folder / f"{name}.{key}.npz") as tmp:
            tmp.write_bytes(buf.getvalue())
        write_text_atomic(json.dumps({**info, "npz_sha256": bytes_sha256(buf.getvalue())}),
                          folder / f"{name}.{key}.json")
    except OSError as exc:  # a read-only library: answer without the copy
        log.info("query library copy not written (%s)", exc)
