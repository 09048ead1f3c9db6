"""Ingest: one capture group to a frames Parquet file, and the per-dataset sequence index."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import pyarrow as pa

from srbp.datasets.registry import DatasetSpec
from srbp.frames import write_frames
from srbp.io.parquet import read_metadata, with_metadata, write_atomic
from srbp.io.paths import recorded
from srbp.topology import load as load_topology

log = logging.getLogger(__name__)

#: Column name -> description of the dataset index.
INDEX_COLUMNS: dict[str, str] = {
    "sequence_id": "unique sequence id (as in the frames files)",
    "dataset": "dataset name",
    "label": "class name",
    "group": "capture group (SBU set)",
    "fold": "cross-validation fold of the group (1..5); null if the group has none",
    "n_frames": "number of frames kept",
    "n_persons": "number of people",
    "participants": "who plays persons A, B, ... (comma-separated)",
    "n_repairs": "number of repairs made while reading (frame-number gaps, duplicate lines)",
    "source": "source file (or generator)",
    "checksum": "SHA-256 of the source file (synthetic: of the generated positions)",
    "frames_file": "frames Parquet file holding the sequence (relative to the results folder)",
}


def ingest_group(
    spec: DatasetSpec, group: str, out: str | Path, topology: str = "kinect15"
) -> dict:
    """Read (or generate) one capture group and write its frames file atomically.

    The frames' topology is the kind's (:meth:`DatasetKind.frames_topology`, e.g. a BVH
    dataset's ``map_to`` target) when it names one, else ``topology``.

    Returns a summary dict (sequences, frames, repairs, seconds). Raises
    :class:`srbp.errors.CaptureError` on bad input, before anything is written.
    """
    t0 = time.perf_counter()
    topo = spec.kind_impl.frames_topology(spec) or load_topology(topology)
    captures = spec.read_group(group)
    repairs = sum(len(c.repairs) for c in captures)
    write_frames(captures, out, topo, extra_meta={"dataset": spec.name, "group": group,
                                                  "dataset_kind": spec.kind})
    summary = {
        "dataset": spec.name,
        "group": group,
        "sequences": len(captures),
        "frames": sum(c.n_frames for c in captures),
        "repairs": repairs,
        "seconds": round(time.perf_counter() - t0, 4),
    }
    log.info(
        "%s/%s: %d sequences, %d frames, %d repairs -> %s",
        spec.name, group, summary["sequences"], summary["frames"], repairs, out,
    )
    return summary


def build_index(frames_files: list[str | Path], fold_map: dict[str, int], out: str | Path,
                spec: DatasetSpec | None = None) -> int:
    """Write the dataset index (one row per sequence) from the frames files' metadata.

    With ``spec`` (the dataset as configured) the index's metadata records its kind
    (``dataset_kind``) and settings (``dataset_settings``, the entry without ``kind``,
    ``enabled``, ``folds``, ``people``, ``protocols``): what ``srbp query`` reads new captures
    of the library with (:mod:`srbp.query.captures`).

    Returns the number of sequences. Reads only the Parquet footers, not the frames.
    """
    rows: dict[str, list] = {k: [] for k in INDEX_COLUMNS}
    dataset = None
    files = sorted(str(p) for p in frames_files)
    as_recorded = dict(zip(files, recorded(files, [out]), strict=True))  # see srbp.io.paths
    for path in files:
        meta = read_metadata(path)
        group = meta["group"]
        dataset = meta["dataset"]
        for s in meta["sequences"]:
            rows["sequence_id"].append(s["sequence_id"])
            rows["dataset"].append(dataset)
            rows["label"].append(s["label"])
            rows["group"].append(group)
            rows["fold"].append(fold_map.get(group))
            rows["n_frames"].append(s["n_frames"])
            rows["n_persons"].append(s["n_persons"])
            rows["participants"].append(",".join(s["participants"]))
            rows["n_repairs"].append(len(s["repairs"]))
            rows["source"].append(s["source"])
            rows["checksum"].append(s["checksum"])
            rows["frames_file"].append(as_recorded[path])
    types = {"fold": pa.int32(), "n_frames": pa.int32(), "n_persons": pa.int32(),
             "n_repairs": pa.int32()}
    table = pa.table({k: pa.array(v, type=types.get(k, pa.string())) for k, v in rows.items()})
    table = table.sort_by("sequence_id")
    no_fold = sorted({g for g, f in zip(rows["group"], rows["fold"], strict=True) if f is None})
    if no_fold:
        log.warning("groups without a fold (left out of cross-validation): %s", ", ".join(no_fold))
    meta = {"kind": "index", "dataset": dataset, "groups_without_fold": no_fold}
    if spec is not None:
        meta["dataset_kind"] = spec.kind
        meta["dataset_settings"] = {k: spec.options[k] for k in sorted(spec.options)}
    table = with_metadata(table, meta, INDEX_COLUMNS)
    write_atomic(table, out)
    return table.num_rows
