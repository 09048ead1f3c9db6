"""On-disk DTW matrices and feature-sequence loading.

Matrix dataset format
---------------------
A matrix is a *directory* of Parquet files (snappy), each in long form with the columns

* ``query_id`` (string), ``reference_id`` (string): sequence ids;
* ``distance`` (float64): DTW distance in feature units (see :mod:`srbp.dtw.kernel`);
* ``permutation`` (int16), only in a matrix with people unordered (``srbp dtw --people
  unordered``): the distance is the minimum over the permutations of the reference's people
  (:mod:`srbp.dtw.people`), and this column the index, in the manifest's
  ``key.people.permutations``, of the one that reached it (0 = the file's order).

**Both halves are stored**: every unordered pair appears as ``(a, b)`` and ``(b, a)`` with the
same distance, and every sequence has its diagonal row ``(a, a, 0.0)``, so "all distances from
``a``" is a plain filter on ``query_id`` and a pivot gives the full symmetric matrix.  Each file
holds one tile (or a reused part of an earlier matrix, or several of those merged once
there are more than ``max_parts`` of them, see :func:`compact_parts`) and is written
atomically.  Every file's Arrow schema carries, under the key ``b"srbp"``, JSON with
``feature_set``, ``params_digest``, ``dtw_code_version``, ``window`` (null = no band) and the
tile shape.  ``_manifest.json``
(ignored by Parquet readers because of the leading underscore) is written last and lists the
sequence ids in matrix order, the metadata, the part files with their row counts
(``part_rows``; ``n_rows`` = N^2 in all), the SHA-256 of each part file's bytes
(``part_sha256``) and the sequences left out with the reason (``excluded``, see
:func:`srbp.dtw.store.load_feature_sequences`); it marks the matrix complete.
:func:`verify_matrix` checks that a manifest's promise holds (every listed part present with
its recorded row count and digest) before a stored matrix is reused; a manifest without
digests is not trusted (the matrix is recomputed). A part file staged for a later manifest
(a tile of an interrupted run) is sealed with its digest in ``<part>.sha256``
(:func:`seal_part`) and resumed only if it still matches (:func:`sealed_part_ok`).

Reading without loading everything: ``duckdb.sql("select * from read_parquet('DIR/*.parquet')
where query_id = 'x'")``, ``polars.scan_parquet('DIR/*.parquet')``,
``pandas.read_parquet('DIR', filters=[('query_id', '==', 'x')])``.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from srbp.errors import DTWInputError
from srbp.io import scratch
from srbp.io.atomic import atomic_target, write_text_atomic
from srbp.io.digest import file_sha256
from srbp.io.parquet import METADATA_KEY, with_metadata, write_atomic
from srbp.memory import release_free_memory

if TYPE_CHECKING:
    import pandas

log = logging.getLogger(__name__)

MANIFEST = "_manifest.json"
FORMAT = "srbp-dtw-matrix/1"
SCHEMA = pa.schema(
    [
        ("query_id", pa.string()),
        ("reference_id", pa.string()),
        ("distance", pa.float64()),
    ]
)
COLUMN_DOCS = {
    "query_id": "sequence id (row of the matrix)",
    "reference_id": "sequence id (column of the matrix)",
    "distance": "multivariate DTW distance, sqrt of min cumulative squared Euclidean cost "
    "(feature units)",
}
#: Schema of a matrix with people unordered: the distance is the minimum over permutations of
#: the reference's people, ``permutation`` the row of the manifest's ``permutations`` reaching it.
SCHEMA_PEOPLE = SCHEMA.append(pa.field("permutation", pa.int16()))
COLUMN_DOCS_PEOPLE = {
    **COLUMN_DOCS,
    "distance": "multivariate DTW distance minimised over the permutations of the reference's "
    "people, sqrt of min cumulative squared Euclidean cost (feature units)",
    "permutation": "index into the manifest's `permutations` (key.people) of the permutation "
    "of the reference's people that gave the distance (0 = identity, the file's order)",
}


def matrix_schema(people: bool) -> pa.Schema:
    """:data:`SCHEMA` (people in file order) or :data:`SCHEMA_PEOPLE` (people unordered)."""
    return SCHEMA_PEOPLE if people else SCHEMA


def _docs(schema: pa.Schema) -> dict[str, str]:
    return COLUMN_DOCS_PEOPLE if "permutation" in schema.names else COLUMN_DOCS


# --------------------------------------------------------------------------- matrix files
def tile_table(
    q_ids: Sequence[str],
    r_ids: Sequence[str],
    D: np.ndarray,
    both_orientations: bool,
    W: np.ndarray | None = None,
    inverse: np.ndarray | None = None,
) -> pa.Table:
    """Long-form table of a (len(q_ids), len(r_ids)) block ``D``.

    With ``both_orientations`` the transposed rows ``(r, q)`` are appended (for a block off the
    diagonal of the symmetric matrix). ``W`` (same shape, people unordered) adds the column
    ``permutation``; the transposed rows then hold ``inverse[W]`` (each permutation's inverse).
    """
    nq, nr = len(q_ids), len(r_ids)
    ids = pa.array(list(q_ids) + list(r_ids), pa.string())
    qi = np.repeat(np.arange(nq, dtype=np.int32), nr)
    ri = np.tile(np.arange(nq, nq + nr, dtype=np.int32), nq)
    dist = np.ascontiguousarray(D, dtype=np.float64).ravel()
    if both_orientations:
        qi, ri = (
            np.concatenate([qi, ri.reshape(nq, nr).T.ravel()]),
            np.concatenate([ri, qi.reshape(nq, nr).T.ravel()]),
        )
        dist = np.concatenate([dist, np.ascontiguousarray(D.T).ravel()])

    def col(idx: np.ndarray) -> pa.Array:
        return pa.DictionaryArray.from_arrays(pa.array(idx), ids).cast(pa.string())

    if W is None:
        return pa.table([col(qi), col(ri), pa.array(dist)], schema=SCHEMA)
    win = np.ascontiguousarray(W, dtype=np.int16).ravel()
    if both_orientations:
        inv = np.arange(int(W.max(initial=0)) + 1) if inverse is None else np.asarray(inverse)
        win = np.concatenate([win, inv[np.ascontiguousarray(W.T)].astype(np.int16).ravel()])
    return pa.table([col(qi), col(ri), pa.array(dist), pa.array(win, pa.int16())],
                    schema=SCHEMA_PEOPLE)


def write_part(table: pa.Table, path: Path, meta: dict[str, Any]) -> Path:
    """Write one part file atomically with ``meta`` in the schema metadata."""
    return write_atomic(with_metadata(table, meta, _docs(table.schema)), path,
                        row_group_size=1 << 17)


def compact_parts(directory: Path, names: Sequence[str], target: str, meta: dict[str, Any]
                  ) -> str:
    """Merge the part files ``names`` of ``directory`` into one file ``target`` (streamed:
    one part in memory at a time), delete them, and return ``target``.

    Incremental runs copy the previous parts and add a few new tiles, so without this the
    number of small files grows with every new capture group.
    """
    base = matrix_schema("permutation" in pq.read_schema(directory / names[0]).names)
    schema = with_metadata(base.empty_table(), {**meta, "compacted_parts": len(names)},
                           _docs(base)).schema
    with (
        atomic_target(directory / target) as tmp,
        pq.ParquetWriter(tmp, schema, compression="snappy",
                         use_dictionary=["query_id", "reference_id"]) as writer,
    ):
        for name in names:
            writer.write_table(pq.read_table(directory / name, schema=base).cast(schema),
                               row_group_size=1 << 17)
    for name in names:
        (directory / name).unlink()
    return target


def write_manifest(directory: Path, manifest: dict[str, Any]) -> None:
    """Write ``_manifest.json`` atomically (tmp + os.replace)."""
    write_text_atomic(json.dumps(manifest, indent=1, sort_keys=True), directory / MANIFEST)


def read_manifest(path: str | Path) -> dict[str, Any]:
    """The manifest of a complete matrix dataset (``FileNotFoundError`` if incomplete)."""
    p = Path(path) / MANIFEST
    if not p.exists():
        raise FileNotFoundError(f"{path}: no {MANIFEST}: not a complete DTW matrix dataset")
    return json.loads(p.read_text())


def part_digests(directory: Path, names: Iterable[str]) -> dict[str, str]:
    """SHA-256 of each part file ``names`` of ``directory`` (the manifest's ``part_sha256``)."""
    return {n: file_sha256(directory / n) for n in sorted(names)}


def _seal(part: Path) -> Path:
    return part.with_name(part.name + ".sha256")


def seal_part(part: str | Path) -> None:
    """Record the SHA-256 of a staged part file beside it (``<part>.sha256``)."""
    part = Path(part)
    write_text_atomic(file_sha256(part) + "\n", _seal(part))


def sealed_part_ok(part: Path) -> bool:
    """Whether a staged part file exists with the digest :func:`seal_part` recorded; one that
    does not is logged in one line and deleted (with its seal), so that it is recomputed."""
    if not part.exists():
        return False
    try:
        ok = _seal(part).read_text().strip() == file_sha256(part)
    except OSError:
        ok = False
    if not ok:
        log.warning("%s: repaired: staged part does not match its recorded digest, "
                    "recomputed", part)
        part.unlink(missing_ok=True)
        _seal(part).unlink(missing_ok=True)
    return ok


def drop_seals(directory: Path) -> None:
    """Delete the seals of staged parts once a manifest records their digests."""
    for f in directory.glob("*.parquet.sha256"):
        f.unlink(missing_ok=True)


def part_rows(directory: Path, names: Iterable[str]) -> dict[str, int]:
    """Row count of each part file ``names`` of ``directory`` (from the Parquet footers)."""
    return {n: pq.read_metadata(directory / n).num_rows for n in sorted(names)}


def verify_matrix(path: str | Path) -> str | None:
    """Why a stored matrix cannot be trusted, or ``None`` when it can.

    Checks the manifest's promise without reading the distances: it exists, every part it
    lists is present with the row count and the SHA-256 it records, and the rows add up to
    N^2 (both halves and the diagonal). A manifest without digests (``part_sha256``) is not
    trusted.
    """
    path = Path(path)
    try:
        man = read_manifest(path)
    except FileNotFoundError:
        return f"no {MANIFEST} (not complete)"
    except ValueError as exc:
        return f"{MANIFEST} is not valid JSON ({exc})"
    names = list(man.get("parts") or [])
    recorded = man.get("part_rows") or {}
    digests = man.get("part_sha256")
    if not isinstance(digests, dict) or set(digests) != set(names):
        return f"{MANIFEST} records no digest of its parts (recompute)"
    total = 0
    for name in names:
        f = path / name
        if not f.is_file():
            return f"part {name} listed in {MANIFEST} is missing"
        try:
            rows = pq.read_metadata(f).num_rows
        except (OSError, pa.ArrowException) as exc:
            return f"part {name} is unreadable ({exc})"
        if name in recorded and rows != recorded[name]:
            return f"part {name} has {rows} rows, {MANIFEST} records {recorded[name]}"
        if file_sha256(f) != digests[name]:
            return f"part {name} does not match the digest {MANIFEST} records"
        total += rows
    n = len(man.get("ids") or [])
    if total != n * n:
        return f"its parts hold {total} rows, a complete matrix of {n} sequences has {n * n}"
    return None


def part_files(path: str | Path) -> list[Path]:
    """The Parquet part files of a matrix dataset, sorted by name: those its manifest lists
    (:class:`~srbp.errors.DTWInputError` if one is missing), or every ``*.parquet`` file of
    a folder without a manifest."""
    path = Path(path)
    try:
        names = read_manifest(path).get("parts")
    except FileNotFoundError:
        names = None
    if names is None:
        return sorted(path.glob("*.parquet"))
    missing = [n for n in names if not (path / n).is_file()]
    if missing:
        raise DTWInputError(f"{path}: part {missing[0]} listed in {MANIFEST} is missing "
                            f"({len(missing)} of {len(names)} parts missing)")
    return sorted(path / n for n in names)


def read_excluded(path: str | Path) -> dict[str, str]:
    """Sequences the matrix leaves out (id -> reason), as its manifest records them."""
    try:
        return dict(read_manifest(path).get("excluded") or {})
    except FileNotFoundError:
        return {}


def read_long(path: str | Path) -> pandas.DataFrame:
    """All rows of a matrix dataset as a DataFrame ``query_id, reference_id, distance``
    (both orientations of every pair plus the zero diagonal, see the module docstring), and
    ``permutation`` for a matrix with people unordered."""
    files = part_files(path)
    if not files:
        raise FileNotFoundError(f"{path}: no Parquet part files")
    schema = matrix_schema("permutation" in pq.read_schema(files[0]).names)
    tables = [pq.read_table(f, schema=schema) for f in files]
    return pa.concat_tables(tables).to_pandas()  # needs pandas; the DTW jobs never load it


def read_matrix(path: str | Path) -> tuple[list[str], np.ndarray]:
    """The full matrix of a dataset: ``(ids, D)`` with D (N, N) float64 symmetric, D[i, j]
    the distance between ``ids[i]`` and ``ids[j]``.

    Ids are in manifest order (sorted by id for matrices written by this package).  Reads one
    part file at a time; raises :class:`~srbp.errors.DTWInputError` (a ``ValueError``) naming
    the matrix and the first missing pair if an entry is missing. A large D lives in a
    memory-mapped scratch file (:mod:`srbp.io.scratch`: file-backed pages, not the job's own
    memory); the same numbers either way.
    """
    try:
        ids = list(read_manifest(path)["ids"])
    except FileNotFoundError:
        ids = None
    files = part_files(path)
    if ids is None:
        seen: set[str] = set()
        for f in files:
            col = pq.read_table(f, columns=["query_id"], read_dictionary=["query_id"]).column(0)
            seen.update(pc.unique(col).to_pylist())
        ids = sorted(seen - {None})  # a row without an id is skipped
    D, missing = _read_square(files, ids, "distance", np.nan, np.float64, np.isnan)
    if missing is not None:
        i, j = missing
        raise DTWInputError(
            f"{path}: incomplete matrix, no distance for ({ids[i]!r}, {ids[j]!r})"
        )
    return ids, D


def _read_square(files: Sequence[Path], ids: Sequence[str], column: str, fill: float | int,
                 dtype: type, missing: Any) -> tuple[np.ndarray, tuple[int, int] | None]:
    """The (N, N) array of ``column`` over ``ids`` x ``ids`` (:func:`_scatter_column`, into
    a scratch array filled with ``fill``) and its first entry where ``missing`` holds
    (:func:`_first_where`), ``None`` if none."""
    A = scratch.full((len(ids), len(ids)), fill, dtype=dtype)
    _scatter_column(files, ids, column, A)
    release_free_memory()  # the decoded batches
    return A, _first_where(A, missing)


#: rows of a matrix checked at a time by :func:`_first_where`
CHECK_ROWS = 256


def _first_where(A: np.ndarray, test: Any) -> tuple[int, int] | None:
    """The first ``(i, j)`` (row-major) where ``test(A)`` holds, or ``None``; tested
    :data:`CHECK_ROWS` rows at a time (no (N, N) boolean array)."""
    for a in range(0, len(A), CHECK_ROWS):
        hit = test(A[a:a + CHECK_ROWS])
        if hit.any():
            i, j = np.argwhere(hit)[0]
            return a + int(i), int(j)
    return None


#: rows of a part file decoded at a time by :func:`_scatter_column`
READ_BATCH_ROWS = 1 << 20


def _positions(col: pa.Array, value_set: pa.Array) -> np.ndarray:
    """Row positions in ``value_set`` of the ids ``col`` (-1 for an id not in it). A
    dictionary column is mapped through its dictionary: no id string is decoded per row."""
    if pa.types.is_dictionary(col.type):
        lookup = pc.index_in(col.dictionary, value_set=value_set).fill_null(-1).to_numpy()
        pos = lookup[col.indices.fill_null(0).to_numpy(zero_copy_only=False)]
        if col.null_count:
            pos[col.is_null().to_numpy(zero_copy_only=False)] = -1
        return pos
    return pc.index_in(col, value_set=value_set).fill_null(-1).to_numpy()


def _scatter_column(files: Sequence[Path], ids: Sequence[str], column: str,
                    out: np.ndarray) -> None:
    """``out[i, j] = column`` for every row ``(ids[i], ids[j], column)`` of ``files``, rows
    of an id outside ``ids`` skipped. Streams one row group (at most :data:`READ_BATCH_ROWS`
    rows) at a time with the ids kept dictionary-encoded and without pre-buffering (which
    would read every column chunk of the file into memory first), so a matrix of 25 million
    rows (N = 5,000, one compacted part) needs about ``out`` plus a few tens of MiB, not the
    table decoded whole."""
    value_set = pa.array(list(ids), pa.string())
    for f in files:
        with pq.ParquetFile(f, read_dictionary=["query_id", "reference_id"],
                            pre_buffer=False) as pf:
            for group in range(pf.num_row_groups):
                for batch in pf.iter_batches(batch_size=READ_BATCH_ROWS, row_groups=[group],
                                             columns=["query_id", "reference_id", column]):
                    qi = _positions(batch.column(0), value_set)
                    ri = _positions(batch.column(1), value_set)
                    keep = (qi >= 0) & (ri >= 0)
                    values = batch.column(2).to_numpy(zero_copy_only=False)
                    out[qi[keep], ri[keep]] = values[keep]


def read_permutations(path: str | Path) -> tuple[list[str], np.ndarray, list[list[str]]]:
    """People unordered: ``(ids, W, roles)``, ``W`` (N, N) int16 the row of ``roles`` (the
    manifest's ``key.people.permutations``, e.g. ``[["A", "B"], ["B", "A"]]``: the reference's
    person matched with the query's A, B, ...) that gave each distance.

    Raises :class:`~srbp.errors.DTWInputError` for a matrix with people in file order.
    """
    man = read_manifest(path)
    people = (man.get("key") or {}).get("people")
    if not people:
        raise DTWInputError(f"{path}: a matrix with people in file order has no permutations")
    ids = list(man["ids"])
    W, missing = _read_square(part_files(path), ids, "permutation", -1, np.int16,
                              lambda block: block < 0)
    if missing is not None:
        i, j = missing
        raise DTWInputError(f"{path}: no permutation for ({ids[i]!r}, {ids[j]!r})")
    return ids, W, [list(r) for r in people["permutations"]]


def matrix_people(path: str | Path) -> str:
    """``"ordered"`` (people in file order) or ``"unordered"`` (the minimum over permutations of
    the people; groups of interchangeable roles count as unordered) of a stored matrix."""
    try:
        people = (read_manifest(path).get("key") or {}).get("people")
    except FileNotFoundError:
        return "ordered"
    return "unordered" if people else "ordered"


def filter_part(path: Path, keep_ids: Iterable[str]) -> pa.Table:
    """Rows of one part file whose two ids are both in ``keep_ids`` (every column kept)."""
    t = pq.read_table(path, schema=matrix_schema("permutation" in pq.read_schema(path).names))
    ids = pa.array(sorted(set(keep_ids)), pa.string())
    mask = pc.and_(
        pc.is_in(t["query_id"], value_set=ids), pc.is_in(t["reference_id"], value_set=ids)
    )
    return t.filter(mask)


# --------------------------------------------------------------------------- feature files
def feature_metadata(paths: Sequence[str | Path]) -> dict[str, Any]:
    """``feature_set`` and ``params_digest`` shared by feature files (``ValueError`` if they
    differ or are missing)."""
    if not paths:
        raise DTWInputError("no feature files given")
    found = None
    for p in paths:
        raw = (pq.read_schema(p).metadata or {}).get(METADATA_KEY)
        meta = json.loads(raw) if raw else {}
        key = {k: meta.get(k) for k in ("feature_set", "params_digest")}
        if None in key.values():
            raise DTWInputError(f"{p}: schema metadata lacks feature_set / params_digest")
        if found is not None and key != found:
            raise DTWInputError(f"{p}: feature set {key} differs from {found} of {paths[0]}")
        found = key
    assert found is not None
    return found


def _fill_nan(x: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Linear interpolation of non-finite values per column over ``frames``; values before the
    first / after the last finite one take the nearest finite value."""
    out = x.copy()
    for k in range(x.shape[1]):
        col = x[:, k]
        ok = np.isfinite(col)
        if not ok.all():
            out[:, k] = np.interp(frames, frames[ok], col[ok])
    return out


def load_feature_sequences(
    paths: Sequence[str | Path],
) -> tuple[list[str], list[np.ndarray], dict[str, str]]:
    """Read feature Parquet files of one feature set into DTW input sequences.

    Each file has ``sequence_id`` (string or dictionary<string>), ``frame`` (int, 0-based) and
    one float64 column per feature (in file order; all files must have the same columns).

    Returns ``(ids, seqs, excluded)``: ids sorted; ``seqs[i]`` (T_i, K) float64 ordered by frame,
    where non-finite values are linearly interpolated over the frame number (edge gaps take the
    nearest valid frame's value); ``excluded`` maps the id of every sequence with no valid
    frame (a frame with all features finite) to the reason, also logged as a warning.
    """
    feature_cols: list[str] | None = None
    parts: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for p in paths:
        with pq.ParquetFile(p) as pf:  # not read_table: that loads pyarrow.dataset + pandas
            t = pf.read()
        cols = [c for c in t.column_names if c not in ("sequence_id", "frame")]
        if "sequence_id" not in t.column_names or "frame" not in t.column_names:
            raise DTWInputError(f"{p}: needs columns sequence_id and frame")
        if feature_cols is None:
            feature_cols = cols
        elif cols != feature_cols:
            raise DTWInputError(f"{p}: feature columns differ from those of {paths[0]}")
        sid = t.column("sequence_id")
        if pa.types.is_dictionary(sid.type):
            sid = sid.cast(pa.string())
        sid = np.asarray(sid.to_numpy(zero_copy_only=False), dtype=object)
        frame = t.column("frame").to_numpy().astype(np.int64)
        X = (
            np.column_stack(
                [t.column(c).to_numpy(zero_copy_only=False).astype(np.float64) for c in cols]
            )
            if cols
            else np.zeros((len(frame), 0))
        )
        uniq, inverse = np.unique(sid.astype(str), return_inverse=True)
        # the rows of each sequence, ascending: one stable sort, not one scan per sequence
        by_seq = np.argsort(inverse, kind="stable")
        ends = np.cumsum(np.bincount(inverse, minlength=len(uniq)))
        for u, name in enumerate(uniq):
            rows = by_seq[ends[u - 1] if u else 0:ends[u]]
            if name in parts:
                raise DTWInputError(f"{p}: sequence {name!r} also appears in another file")
            f = frame[rows]
            order = np.argsort(f, kind="stable")
            f = f[order]
            if len(f) > 1 and (np.diff(f) == 0).any():
                raise DTWInputError(f"{p}: sequence {name!r} has duplicate frame numbers")
            parts[name] = (f, X[rows[order]])
    ids: list[str] = []
    seqs: list[np.ndarray] = []
    excluded: dict[str, str] = {}
    for name in sorted(parts):
        f, X = parts[name]
        valid = np.isfinite(X).all(axis=1)
        if not valid.any():
            excluded[name] = f"no valid frame (all {len(f)} frames have NaN features)"
            log.warning("DTW: excluding sequence %s: %s", name, excluded[name])
            continue
        ids.append(name)
        seqs.append(_fill_nan(X, f.astype(np.float64)) if not valid.all() else X)
    return ids, seqs, excluded
