"""Frames model: Parquet round trip, schema, metadata, readers."""

from __future__ import annotations

from pathlib import Path

import duckdb
import numpy as np
import pandas as pd
import polars as pl
import pyarrow.parquet as pq

from srbp.frames import FRAME_SCHEMA, Capture, read_captures, write_frames
from srbp.io.parquet import read_metadata
from srbp.topology import load


def _captures() -> list[Capture]:
    rng = np.random.default_rng(1)
    out = []
    for k, (T, P) in enumerate([(5, 2), (3, 3), (7, 2)]):
        out.append(
            Capture(
                sequence_id=f"toy/g1/{k:02d}/001",
                dataset="toy",
                group="g1",
                label=["a", "b", "a"][k],
                positions=rng.normal(size=(T, P, 15, 3)),
                source_frames=np.arange(T) * 2 + 10,
                fps=15.0,
                source=f"file{k}",
                checksum=f"c{k}",
            )
        )
    return out


def test_round_trip_and_readers(tmp_path: Path) -> None:
    topo = load("kinect15")
    caps = _captures()
    path = write_frames(caps, tmp_path / "g1.parquet", topo)
    back = list(read_captures(path))
    assert [c.sequence_id for c in back] == [c.sequence_id for c in caps]
    for a, b in zip(caps, back, strict=True):
        np.testing.assert_array_equal(a.positions, b.positions)
        np.testing.assert_array_equal(a.source_frames, b.source_frames)
        np.testing.assert_allclose(b.time_s, np.arange(a.n_frames) * 2 / 15, atol=1e-6)
        assert (a.label, a.persons) == (b.label, b.persons)
    schema = pq.read_schema(path)
    assert schema.names == FRAME_SCHEMA.names
    assert str(schema.field("frame").type) == "int32"
    assert str(schema.field("x").type) == "float"
    meta = read_metadata(path)
    assert [s["checksum"] for s in meta["sequences"]] == ["c0", "c1", "c2"]
    assert meta["package_version"]
    df = pd.read_parquet(path)
    assert len(df) == sum(c.n_frames * c.n_persons * 15 for c in caps)
    assert pl.read_parquet(path).filter(pl.col("person") == "C").height == 3 * 15
    rows = duckdb.sql(
        f"select sequence_id, max(frame) from read_parquet('{path}') group by 1 order by 1"
    ).fetchall()
    assert rows == [("toy/g1/00/001", 4), ("toy/g1/01/001", 2), ("toy/g1/02/001", 6)]


def test_deterministic_bytes(tmp_path: Path) -> None:
    topo = load("kinect15")
    a = write_frames(_captures(), tmp_path / "a.parquet", topo)
    b = write_frames(_captures(), tmp_path / "b.parquet", topo)
    assert a.read_bytes() == b.read_bytes()


def test_topology_in_metadata_keeps_limb_order(tmp_path: Path) -> None:
    """Limb order is column order of SRBP limb features: metadata must not reorder it."""
    topo = load("kinect15")
    path = write_frames(_captures(), tmp_path / "g1.parquet", topo)
    stored = read_metadata(path)["topology"]
    assert list(stored["limbs"]) == list(topo.limb_names)
    assert list(stored["joints"]) == list(topo.joints)
