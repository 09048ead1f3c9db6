"""The in-memory capture model and the tidy Parquet *frames* table.

A :class:`Capture` is one sequence: positions of shape ``(T, P, J, 3)`` in metres, float32,
all ``P`` people in one world frame with the topology's vertical axis up. A frames file holds
the captures of one capture group (an SBU set folder, a synthetic set, ...) as a long table with
one row per (sequence, frame, person, joint); see :data:`FRAME_COLUMNS`.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from srbp.errors import InputError
from srbp.io.parquet import read_metadata, with_metadata, write_atomic
from srbp.topology import Topology, from_dict

#: letters of the default person ids (:func:`default_person_ids`)
PERSON_IDS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"

#: Column name -> description (units, meaning); stored in the Parquet field metadata.
FRAME_COLUMNS: dict[str, str] = {
    "sequence_id": "unique sequence id '<dataset>/<group>/<class>/<seq>'",
    "dataset": "dataset name (sbu, synthetic, ...)",
    "group": "capture group, the unit of ingest (an SBU set folder such as s01s02)",
    "label": "class name (e.g. 'punching')",
    "frame": "0-based frame index within the sequence (int32)",
    "source_frame": "frame number as recorded in the source file (int32)",
    "time_s": "time since the sequence's first frame, seconds (from source frame numbers / fps)",
    "person": "person id within the sequence: A, B, C, ...",
    "joint": "joint name in the topology",
    "x": "x coordinate, metres (float32)",
    "y": "y coordinate, metres (float32); +Y is up for kinect15",
    "z": "z coordinate, metres (float32)",
}

FRAME_SCHEMA = pa.schema(
    [
        ("sequence_id", pa.dictionary(pa.int32(), pa.string())),
        ("dataset", pa.dictionary(pa.int32(), pa.string())),
        ("group", pa.dictionary(pa.int32(), pa.string())),
        ("label", pa.dictionary(pa.int32(), pa.string())),
        ("frame", pa.int32()),
        ("source_frame", pa.int32()),
        ("time_s", pa.float32()),
        ("person", pa.dictionary(pa.int32(), pa.string())),
        ("joint", pa.dictionary(pa.int32(), pa.string())),
        ("x", pa.float32()),
        ("y", pa.float32()),
        ("z", pa.float32()),
    ]
)


def default_person_ids(n_persons: int) -> tuple[str, ...]:
    """The default person ids of ``n_persons`` people: ``A, B, ..., Z``, then ``AA, AB, ...``
    (spreadsheet-column style), so any number of people gets distinct, dot-free names."""
    out: list[str] = []
    for k in range(n_persons):
        name, q = "", k + 1
        while q:
            q, r = divmod(q - 1, len(PERSON_IDS))
            name = PERSON_IDS[r] + name
        out.append(name)
    return tuple(out)


def person_labels(n_persons: int, persons: Sequence[str] | None = None) -> tuple[str, ...]:
    """``persons`` checked against ``n_persons``, or :func:`default_person_ids`
    (``A, B, C, ...``); :class:`~srbp.errors.InputError` for a bad label.

    Feature column names are ``<person>.<joint, bone or part>`` (joined by ``~`` for a pair),
    so a person label may not contain ``.`` or ``~``.
    """
    if persons is None:
        return default_person_ids(n_persons)
    labels = tuple(str(p) for p in persons)
    bad = [p for p in labels if not p or "." in p or "~" in p]
    if bad:
        raise InputError(f"person labels must be non-empty without '.' or '~': {bad}")
    if len(labels) != n_persons:
        raise InputError(f"{len(labels)} person labels for {n_persons} people")
    if len(set(labels)) != len(labels):
        raise InputError(f"person labels must be unique: {labels}")
    return labels


def as_positions(pos: np.ndarray, n_joints: int) -> np.ndarray:
    """``pos`` as a float64 ``(T, P, J, 3)`` array (metres) with ``J == n_joints``, else
    :class:`~srbp.errors.InputError`."""
    arr = np.asarray(pos, dtype=np.float64)
    if arr.ndim != 4 or arr.shape[-1] != 3:
        raise InputError(f"positions must be (T, P, J, 3), not {arr.shape}")
    if arr.shape[2] != n_joints:
        raise InputError(f"positions have {arr.shape[2]} joints, the topology {n_joints}")
    return arr


@dataclass
class Capture:
    """One multi-person sequence.

    Attributes
    ----------
    sequence_id:
        unique id, ``"<dataset>/<group>/<class folder>/<sequence folder>"`` for SBU.
    positions:
        ``(T, P, J, 3)`` float32, metres, world frame, vertical axis as in the topology.
    source_frames:
        ``(T,)`` int32 frame numbers as recorded in the source (strictly increasing).
    fps:
        frames per second of the source numbering (``time_s = (source_frame - first) / fps``).
    persons:
        person ids on the person axis, one per person (default ``A, B, ..., Z, AA, ...``:
        :func:`default_person_ids`); any number of people ``P >= 1``.
    participants:
        who plays each person (e.g. SBU ``("s01", "s02")``), if known.
    checksum:
        SHA-256 of the source bytes (or of the generated positions for synthetic data).
    repairs:
        human-readable notes of repairs applied while reading (e.g. frame-number gaps).
    metadata:
        per-sequence metadata of the source (a manifest's other columns: name -> text);
        written to the frames file's metadata when not empty, and into the dataset index.
    """

    sequence_id: str
    dataset: str
    group: str
    label: str
    positions: np.ndarray
    source_frames: np.ndarray
    fps: float
    source: str = ""
    persons: tuple[str, ...] = ()
    participants: tuple[str, ...] = ()
    checksum: str = ""
    repairs: list[str] = field(default_factory=list)
    metadata: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float32)
        if self.positions.ndim != 4 or self.positions.shape[-1] != 3:
            raise InputError(f"{self.sequence_id}: positions must be (T, P, J, 3)")
        self.source_frames = np.asarray(self.source_frames, dtype=np.int32)
        if not self.persons:
            self.persons = default_person_ids(self.positions.shape[1])
        self.persons = tuple(str(p) for p in self.persons)
        if len(self.persons) != self.positions.shape[1] or len(set(self.persons)) != len(
            self.persons
        ):
            raise InputError(
                f"{self.sequence_id}: {self.positions.shape[1]} people need as many distinct "
                f"person ids, not {self.persons}"
            )

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_persons(self) -> int:
        return int(self.positions.shape[1])

    @property
    def time_s(self) -> np.ndarray:
        return ((self.source_frames - self.source_frames[0]) / self.fps).astype(np.float32)


def _dict_array(values: np.ndarray, categories: list[str]) -> pa.DictionaryArray:
    return pa.DictionaryArray.from_arrays(
        pa.array(values, type=pa.int32()), pa.array(categories, type=pa.string())
    )


def captures_to_table(captures: Iterable[Capture], topology: Topology) -> pa.Table:
    """Long table (one row per sequence, frame, person, joint) in :data:`FRAME_SCHEMA` order."""
    caps = list(captures)
    joints = list(topology.joints)
    J = len(joints)
    seq_ids = [c.sequence_id for c in caps]
    datasets = sorted({c.dataset for c in caps})
    groups = sorted({c.group for c in caps})
    labels = sorted({c.label for c in caps})
    persons = sorted({p for c in caps for p in c.persons})
    cols: dict[str, list[np.ndarray]] = {k: [] for k in FRAME_SCHEMA.names}
    for si, c in enumerate(caps):
        T, P, Jc, _ = c.positions.shape
        if Jc != J:
            raise InputError(f"{c.sequence_id}: {Jc} joints, topology {topology.name} has {J}")
        n = T * P * J
        cols["sequence_id"].append(np.full(n, si, np.int32))
        cols["dataset"].append(np.full(n, datasets.index(c.dataset), np.int32))
        cols["group"].append(np.full(n, groups.index(c.group), np.int32))
        cols["label"].append(np.full(n, labels.index(c.label), np.int32))
        cols["frame"].append(np.repeat(np.arange(T, dtype=np.int32), P * J))
        cols["source_frame"].append(np.repeat(c.source_frames, P * J))
        cols["time_s"].append(np.repeat(c.time_s, P * J))
        pidx = np.array([persons.index(p) for p in c.persons], np.int32)
        cols["person"].append(np.tile(np.repeat(pidx, J), T))
        cols["joint"].append(np.tile(np.arange(J, dtype=np.int32), T * P))
        flat = c.positions.reshape(-1, 3)
        cols["x"].append(flat[:, 0])
        cols["y"].append(flat[:, 1])
        cols["z"].append(flat[:, 2])

    def cat(name: str, dtype) -> np.ndarray:
        parts = cols[name]
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype)

    arrays = {
        "sequence_id": _dict_array(cat("sequence_id", np.int32), seq_ids),
        "dataset": _dict_array(cat("dataset", np.int32), datasets),
        "group": _dict_array(cat("group", np.int32), groups),
        "label": _dict_array(cat("label", np.int32), labels),
        "frame": pa.array(cat("frame", np.int32)),
        "source_frame": pa.array(cat("source_frame", np.int32)),
        "time_s": pa.array(cat("time_s", np.float32)),
        "person": _dict_array(cat("person", np.int32), persons),
        "joint": _dict_array(cat("joint", np.int32), joints),
        "x": pa.array(cat("x", np.float32)),
        "y": pa.array(cat("y", np.float32)),
        "z": pa.array(cat("z", np.float32)),
    }
    return pa.table(arrays, schema=FRAME_SCHEMA)


def write_frames(
    captures: Iterable[Capture],
    path: str | Path,
    topology: Topology,
    extra_meta: dict | None = None,
) -> Path:
    """Write captures of one group to a frames Parquet file (atomic)."""
    caps = list(captures)
    table = captures_to_table(caps, topology)
    meta = {
        "kind": "frames",
        "units": {"x": "m", "y": "m", "z": "m", "time_s": "s"},
        "topology": topology.to_dict(),
        "topology_digest": topology.digest,
        "fps": sorted({c.fps for c in caps}),
        "sequences": [
            {
                "sequence_id": c.sequence_id,
                "label": c.label,
                "n_frames": c.n_frames,
                "n_persons": c.n_persons,
                "persons": list(c.persons),
                "participants": list(c.participants),
                "source": c.source,
                "checksum": c.checksum,
                "repairs": list(c.repairs),
                **({"metadata": dict(c.metadata)} if c.metadata else {}),
            }
            for c in caps
        ],
        **(extra_meta or {}),
    }
    table = with_metadata(table, meta, FRAME_COLUMNS)
    return write_atomic(table, path)


def read_captures(path: str | Path, topology: Topology | None = None) -> Iterator[Capture]:
    """Yield the captures stored in a frames Parquet file, in file order.

    ``topology`` defaults to the one stored in the file's metadata; joints are ordered as in it.
    """
    meta = read_metadata(path)
    if topology is None:
        topology = from_dict(meta["topology"], source=f"{path}:metadata")
    fps_list = meta.get("fps") or [np.nan]
    persons_of = {
        str(q.get("sequence_id")): [str(p) for p in q["persons"]]
        for q in meta.get("sequences", [])
        if isinstance(q, dict) and q.get("persons")
    }
    table = pq.read_table(path)
    joints = {j: k for k, j in enumerate(topology.joints)}
    seq = table.column("sequence_id").combine_chunks()
    seq_codes = seq.indices.to_numpy()
    seq_names = seq.dictionary.to_pylist()

    def codes(name: str) -> tuple[np.ndarray, list[str]]:
        col = table.column(name).combine_chunks()
        return col.indices.to_numpy(), col.dictionary.to_pylist()

    ds_c, ds_n = codes("dataset")
    gr_c, gr_n = codes("group")
    lb_c, lb_n = codes("label")
    pe_c, pe_n = codes("person")
    jo_c, jo_n = codes("joint")
    jmap = np.array([joints[j] for j in jo_n], np.int64)
    frame = table.column("frame").to_numpy()
    sframe = table.column("source_frame").to_numpy()
    xyz = np.stack([table.column(k).to_numpy() for k in ("x", "y", "z")], axis=1)
    # rows of one sequence are contiguous; keep first-appearance order
    change = np.flatnonzero(np.diff(seq_codes)) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [len(seq_codes)]])
    for s, e in zip(starts, ends, strict=True):
        if e <= s:
            continue
        present = {pe_n[c] for c in np.unique(pe_c[s:e])}
        stored = persons_of.get(seq_names[seq_codes[s]])
        # person-axis order as written (metadata); files without it: sorted ids
        persons_here = stored if stored and set(stored) == present else sorted(present)
        pidx = {p: k for k, p in enumerate(persons_here)}
        pmap = np.array([pidx.get(p, -1) for p in pe_n], np.int64)
        T = int(frame[s:e].max()) + 1
        pos = np.full((T, len(persons_here), len(joints), 3), np.nan, np.float32)
        pos[frame[s:e], pmap[pe_c[s:e]], jmap[jo_c[s:e]]] = xyz[s:e]
        src = np.zeros(T, np.int32)
        src[frame[s:e]] = sframe[s:e]
        yield Capture(
            sequence_id=seq_names[seq_codes[s]],
            dataset=ds_n[ds_c[s]],
            group=gr_n[gr_c[s]],
            label=lb_n[lb_c[s]],
            positions=pos,
            source_frames=src,
            fps=float(fps_list[0]),
            source=str(path),
            persons=tuple(persons_here),
        )
