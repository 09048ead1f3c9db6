"""Ingest: one capture group to a frames Parquet file, and the per-dataset sequence index."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import pyarrow as pa

from srbp.datasets.registry import DatasetSpec
from srbp.errors import ConfigError
from srbp.frames import write_frames
from srbp.io.parquet import read_metadata, with_metadata, write_atomic
from srbp.io.paths import recorded
from srbp.topology import load as load_topology

log = logging.getLogger(__name__)

_TEXT, _COUNT = pa.string(), pa.int32()
#: The dataset index's columns: name -> (Arrow type, description).
INDEX_COLUMNS: dict[str, tuple[pa.DataType, str]] = {
    "sequence_id": (_TEXT, "unique sequence id (as in the frames files)"),
    "dataset": (_TEXT, "dataset name"),
    "label": (_TEXT, "class name"),
    "group": (_TEXT, "capture group (an SBU set folder, a synthetic set, a group of a bvh or "
                     "table dataset)"),
    "fold": (_COUNT, "cross-validation fold of the group (1, 2, ...); null if the group has "
                     "none"),
    "n_frames": (_COUNT, "number of frames kept"),
    "n_persons": (_COUNT, "number of people"),
    "participants": (_TEXT, "who plays persons A, B, ... (comma-separated)"),
    "n_repairs": (_COUNT, "number of repairs made while reading (frame-number gaps, duplicate "
                          "lines)"),
    "source": (_TEXT, "source file (or generator)"),
    "checksum": (_TEXT, "SHA-256 of the source file (synthetic: of the generated positions)"),
    "frames_file": (_TEXT, "frames Parquet file holding the sequence (relative to the results "
                           "folder)"),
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


def write_quarantine(spec: DatasetSpec, group: str, out: str | Path, error: str,
                     topology: str = "kinect15") -> dict:
    """Write the quarantine record of a group whose ingest failed: a frames file of no
    sequences whose metadata ``quarantined`` holds the one-line ``error`` (the index, the
    features and the inbox's answers leave the group out and list it). Returns the summary."""
    topo = spec.kind_impl.frames_topology(spec) or load_topology(topology)
    write_frames([], out, topo, extra_meta={"dataset": spec.name, "group": group,
                                            "dataset_kind": spec.kind, "quarantined": error})
    log.warning("%s/%s: quarantined (no frames; retried when its files change): %s",
                spec.name, group, error)
    return {"dataset": spec.name, "group": group, "sequences": 0, "frames": 0,
            "quarantined": error}


def build_index(frames_files: list[str | Path], fold_map: dict[str, int], out: str | Path,
                spec: DatasetSpec | None = None,
                refused: dict[str, str] | None = None) -> int:
    """Write the dataset index (one row per sequence) from the frames files' metadata.

    The metadata's ``quarantined`` maps each group left out to its one-line error: the
    ``refused`` names (given), and each frames file that is a quarantine record
    (:func:`write_quarantine`).

    With ``spec`` (the dataset as configured) the index's metadata records its kind
    (``dataset_kind``) and settings (``dataset_settings``, the entry without ``kind``,
    ``enabled``, ``folds``, ``people``, ``protocols``): what ``srbp query`` reads new captures
    of the library with (:mod:`srbp.query.captures`).

    Per-sequence metadata (a manifest's other columns, :class:`srbp.frames.Capture.metadata`)
    become text columns after :data:`INDEX_COLUMNS` (sorted by name; null for a sequence
    without it), each documented in the schema, and ``sequence_metadata`` in the index's
    metadata lists them; a name of an index column is a :class:`ConfigError`.

    Returns the number of sequences. Reads only the Parquet footers, not the frames.
    """
    rows: dict[str, list] = {k: [] for k in INDEX_COLUMNS}
    extra: list[dict[str, str]] = []
    dataset = None
    files = sorted(str(p) for p in frames_files)
    as_recorded = dict(zip(files, recorded(files, [out]), strict=True))  # see srbp.io.paths
    quarantined = dict(refused or {})
    for path in files:
        meta = read_metadata(path)
        group = meta["group"]
        dataset = meta["dataset"]
        if meta.get("quarantined"):
            quarantined[group] = meta["quarantined"]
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
            extra.append(dict(s.get("metadata") or {}))
    table = pa.table({k: pa.array(rows[k], type=t) for k, (t, _) in INDEX_COLUMNS.items()})
    table, docs = _with_sequence_metadata(table, extra)
    table = table.sort_by("sequence_id")
    no_fold = sorted({g for g, f in zip(rows["group"], rows["fold"], strict=True) if f is None})
    if no_fold:
        log.warning("groups without a fold (left out of cross-validation): %s", ", ".join(no_fold))
    meta = {"kind": "index", "dataset": dataset or (spec.name if spec is not None else None),
            "groups_without_fold": no_fold}
    if quarantined:  # (absent when none: the index of a clean dataset is as it was)
        log.warning("groups quarantined (left out): %s", ", ".join(sorted(quarantined)))
        meta["quarantined"] = {g: quarantined[g] for g in sorted(quarantined)}
    if spec is not None:
        meta["dataset_kind"] = spec.kind
        meta["dataset_settings"] = {k: spec.options[k] for k in sorted(spec.options)}
    if docs:  # (absent when none: the index of a dataset without metadata is as it was)
        meta["sequence_metadata"] = list(docs)
    table = with_metadata(table, meta, {**{k: doc for k, (_, doc) in INDEX_COLUMNS.items()},
                                        **docs})
    write_atomic(table, out)
    return table.num_rows


def _with_sequence_metadata(table: pa.Table, extra: list[dict[str, str]]
                            ) -> tuple[pa.Table, dict[str, str]]:
    """``table`` with a text column per metadata name of ``extra`` (one dict per row), and
    the columns' descriptions."""
    names = sorted({k for e in extra for k in e})
    clash = [n for n in names if n in INDEX_COLUMNS]
    if clash:
        raise ConfigError(f"sequence metadata {clash[0]!r} (a manifest column) has the name of "
                          "an index column; rename it")
    docs = {}
    for name in names:
        table = table.append_column(name, pa.array([e.get(name) for e in extra], pa.string()))
        docs[name] = f"per-sequence metadata: the manifest's column {name!r} (text)"
    return table, docs


def sequence_metadata(indexes: list[str | Path]) -> pa.Table | None:
    """``sequence_id`` and the per-sequence metadata columns of dataset indexes (those their
    ``sequence_metadata`` lists), stacked (null where an index lacks a column); ``None`` when
    no index has any."""
    import pyarrow.parquet as pq

    parts = []
    for path in indexes:
        names = read_metadata(path).get("sequence_metadata") or []
        if names:
            parts.append(pq.read_table(path, columns=["sequence_id", *names]))
    return pa.concat_tables(parts, promote_options="default") if parts else None
