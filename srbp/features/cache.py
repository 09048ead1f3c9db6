"""Reusable feature files kept across runs (``srbp features --cache DIR``).

A capture group's features are keyed by the bytes of its frames file, the feature set's name
and parameter digest, an extra key (e.g. a digest of the code) and the topology option
(:meth:`FeatureCache.entry`); a cached file is reused (hard-linked as the output) after a
check that its bytes are those recorded when it was stored (the SHA-256 in the sidecar file
``<entry>.sha256``) and that it is a readable Parquet file holding the rows it records
(:func:`usable`), and every computed group is stored (:meth:`FeatureCache.store`, replacing
that group's older entries). An entry edited in place, or without its digest, is logged in one
line and recomputed.
"""

from __future__ import annotations

import hashlib
import json
import logging
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from srbp.features.extract import extract_groups
from srbp.features.featuresets import FeatureSpec, params_digest
from srbp.io.atomic import link_file, write_text_atomic
from srbp.io.digest import file_sha256
from srbp.topology import Topology

log = logging.getLogger(__name__)


def digest_file(cached: Path) -> Path:
    """The sidecar file holding the SHA-256 of cache entry ``cached``."""
    return cached.with_name(cached.name + ".sha256")


def usable(cached: Path) -> bool:
    """Whether a cache file can be reused: a readable Parquet file holding the number of rows
    its metadata records (``n_frames``) whose bytes have the SHA-256 recorded beside it
    (:func:`digest_file`); a damaged one is logged in one line (and is then recomputed)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from srbp.io.parquet import read_metadata

    try:
        rows = pq.read_metadata(cached).num_rows
        recorded = read_metadata(cached).get("n_frames")
        ok_digest = digest_file(cached).is_file() and (
            digest_file(cached).read_text().strip() == file_sha256(cached))
    except (OSError, ValueError, pa.ArrowException) as exc:
        why = f"unreadable ({exc})"
    else:
        if recorded is not None and rows != recorded:
            why = f"{rows} rows, its metadata records {recorded}"
        elif not ok_digest:
            why = "it does not match its recorded digest"
        else:
            return True
    log.warning("%s: repaired: cache entry is damaged (%s): not reused, recomputed",
                cached, why)
    return False


@dataclass(frozen=True)
class FeatureCache:
    """The cache folder ``folder``, with the extra text ``key`` and the ``topology`` option
    (name or YAML path, or ``None``) in every entry's key."""

    folder: Path
    key: str = ""
    topology: str | None = None

    def entry(self, frames: str | Path, out: str | Path, name: str, spec: FeatureSpec) -> Path:
        """Cache file of one group: ``<out stem>.<20 hex digits>.parquet``."""
        h = hashlib.sha256(Path(frames).read_bytes())
        h.update(json.dumps([name, params_digest(spec), self.key, self.topology]).encode())
        return self.folder / f"{Path(out).stem}.{h.hexdigest()[:20]}.parquet"

    def reuse(self, cached: Path, out: str | Path) -> bool:
        """Link ``cached`` as ``out`` when it exists and is :func:`usable`; whether it did."""
        if not (cached.exists() and usable(cached)):
            return False
        link_file(cached, out)
        log.info("%s: reused %s", out, cached)
        return True

    def store(self, out: str | Path, cached: Path) -> None:
        """Keep the computed ``out`` as ``cached``, replacing the group's older entries."""
        stem = Path(out).stem
        for old in [*cached.parent.glob(f"{stem}.*.parquet"),
                    *cached.parent.glob(f"{stem}.*.parquet.sha256")]:
            old.unlink(missing_ok=True)  # another job may have removed it first
        link_file(out, cached)
        write_text_atomic(file_sha256(cached) + "\n", digest_file(cached))


def extract_cached(frames: Sequence[str], outs: Sequence[str], name: str, spec: FeatureSpec,
                   cache: FeatureCache | None = None, threads: int = 1,
                   scheduler: str | None = None, topology: Topology | None = None
                   ) -> list[dict[str, Any]]:
    """Features ``name`` of every frames file into its output (pairwise), the groups the
    ``cache`` holds reused and the others computed in one
    :func:`~srbp.features.extract.extract_groups` call (then stored in the cache).

    Returns one summary per group: ``{"path", "reused"}`` for a reused one, the extraction's
    summary for a computed one (reused first, in input order).
    """
    summaries: list[dict[str, Any]] = []
    todo: list[tuple[str, str, Path | None]] = []
    for f, out in zip(frames, outs, strict=True):
        cached = cache.entry(f, out, name, spec) if cache is not None else None
        if cached is not None and cache.reuse(cached, out):
            summaries.append({"path": out, "reused": str(cached)})
        else:
            todo.append((f, out, cached))
    if todo:
        results = extract_groups([(f, o) for f, o, _ in todo], name, spec, threads=threads,
                                 scheduler=scheduler, topology=topology)
        for (_, out, cached), result in zip(todo, results, strict=True):
            if cached is not None:
                cache.store(out, cached)
            summaries.append(result.to_dict())
    log.info("features %s: %d group(s) computed, %d reused", name, len(todo),
             len(summaries) - len(todo))
    return summaries
