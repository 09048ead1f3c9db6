"""Parquet writing and reading shared by every stage.

Every file is written atomically: to a temporary file beside the target, then renamed, so a
failed or interrupted job never leaves a half-written output. Schema metadata is stored as
UTF-8 JSON under the key ``srbp`` (plus per-column descriptions in the Arrow field metadata),
which pandas, polars and duckdb ignore harmlessly and ``pyarrow.parquet.read_schema`` shows.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from srbp import __version__
from srbp.io.atomic import atomic_target
from srbp.io.source import check_regular

METADATA_KEY = b"srbp"


def with_metadata(
    table: pa.Table,
    meta: Mapping[str, Any],
    column_docs: Mapping[str, str] | None = None,
) -> pa.Table:
    """Attach ``meta`` (JSON under key ``srbp``) and per-column descriptions to ``table``."""
    docs = dict(column_docs or {})
    fields = []
    for f in table.schema:
        fmeta = dict(f.metadata or {})
        if f.name in docs:
            fmeta[b"description"] = docs[f.name].encode()
        fields.append(f.with_metadata(fmeta) if fmeta else f)
    full = {"package_version": __version__, **meta}
    schema = pa.schema(fields, metadata={METADATA_KEY: json.dumps(full).encode()})
    return table.cast(schema)


def write_atomic(table: pa.Table, path: str | Path, row_group_size: int | None = None) -> Path:
    """Write ``table`` to ``path`` via a temporary file and an atomic rename.

    Compression is snappy (Parquet's default); dictionary encoding is used for every column
    except floating-point ones, whose values rarely repeat (a dictionary page per float column
    made a wide feature file 3x slower to read, see ``benchmarks/bench_dtw.py``); statistics
    are written so that duckdb and polars can prune row groups.
    """
    dictionary = [f.name for f in table.schema if not pa.types.is_floating(f.type)]
    with atomic_target(path) as tmp:
        pq.write_table(
            table,
            tmp,
            compression="snappy",
            use_dictionary=dictionary,
            row_group_size=row_group_size,
            write_statistics=True,
        )
    return Path(path)


def read_metadata(path: str | Path) -> dict[str, Any]:
    """The ``srbp`` metadata dictionary of a Parquet file written by this package (a FIFO or
    device is refused: :class:`~srbp.io.source.NotRegularFileError`, never waited on)."""
    check_regular(path)
    schema = pq.read_schema(path)
    raw = (schema.metadata or {}).get(METADATA_KEY)
    return json.loads(raw) if raw else {}


def column_descriptions(path: str | Path) -> dict[str, str]:
    """Per-column descriptions (units, meaning) stored in a file's Arrow field metadata."""
    schema = pq.read_schema(path)
    out = {}
    for f in schema:
        if f.metadata and b"description" in f.metadata:
            out[f.name] = f.metadata[b"description"].decode()
    return out
