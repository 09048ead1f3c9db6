"""Feature loading and the matrix dataset format."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import duckdb
import numpy as np
import pandas as pd
import polars as pl
import pyarrow.parquet as pq
import pytest

from srbp.dtw import DTW_CODE_VERSION, distance_matrix
from srbp.dtw.store import (
    feature_metadata,
    load_feature_sequences,
    read_long,
    read_matrix,
    verify_matrix,
)
from srbp.dtw.tiles import MatrixKey, compute_matrix_dataset
from tests.dtw.conftest import walks, write_features


# ----------------------------------------------------------------------------- features
def test_load_sorted_interpolated_and_excluded(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    a = np.arange(12.0).reshape(6, 2)  # frames 0..5, column values linear in frame
    a_nan = a.copy()
    a_nan[[0, 3, 5]] = np.nan  # edges -> nearest valid frame, middle -> linear
    a_nan[2] = [100.0, np.nan]  # a partly missing frame keeps its valid value
    b = np.full((3, 2), np.nan)
    c = np.ones((2, 2))
    f1 = write_features(tmp_path / "g1.parquet", {"zeta": c, "alpha": a_nan}, dictionary=True)
    f2 = write_features(tmp_path / "g2.parquet", {"mid": b}, shuffle_frames=True)
    with caplog.at_level(logging.WARNING):
        ids, seqs, excluded = load_feature_sequences([f1, f2])
    assert ids == ["alpha", "zeta"]
    assert list(excluded) == ["mid"] and "no valid frame" in excluded["mid"]
    assert "mid" in caplog.text
    expect = a.copy()
    expect[0] = a[1]
    expect[5] = a[4]
    expect[2, 0] = 100.0
    expect[3, 0] = (100.0 + a[4, 0]) / 2  # between frame 2 (100) and frame 4
    assert np.allclose(seqs[0], expect, rtol=0, atol=1e-12)
    assert seqs[0].dtype == np.float64 and seqs[0].shape == (6, 2)
    assert np.array_equal(seqs[1], c)


def test_frames_reordered(tmp_path: Path) -> None:
    x = np.arange(10.0).reshape(5, 2)
    f = write_features(tmp_path / "g.parquet", {"s": x}, shuffle_frames=True)
    _, seqs, _ = load_feature_sequences([f])
    assert np.array_equal(seqs[0], x)


def test_feature_metadata_must_agree(tmp_path: Path) -> None:
    x = {"s": np.zeros((2, 1))}
    f1 = write_features(tmp_path / "a.parquet", x, digest="d1")
    f2 = write_features(tmp_path / "b.parquet", {"t": np.zeros((2, 1))}, digest="d2")
    assert feature_metadata([f1]) == {"feature_set": "jd", "params_digest": "d1"}
    with pytest.raises(ValueError, match="differs"):
        feature_metadata([f1, f2])


def test_duplicate_sequence_across_files(tmp_path: Path) -> None:
    x = {"s": np.zeros((2, 1))}
    f1 = write_features(tmp_path / "a.parquet", x)
    f2 = write_features(tmp_path / "b.parquet", x)
    with pytest.raises(ValueError, match="also appears"):
        load_feature_sequences([f1, f2])


# ----------------------------------------------------------------------------- matrix dataset
@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[str], np.ndarray]:
    rng = np.random.default_rng(0)
    seqs = walks(rng, 23, 6)
    ids = [f"seq{i:02d}" for i in range(23)][::-1]  # given unsorted
    out = tmp_path_factory.mktemp("m") / "jd"
    compute_matrix_dataset(ids, seqs, out, MatrixKey("jd", "p1", 3), tile_size=8, progress=False)
    order = np.argsort(ids)
    M = distance_matrix([seqs[i] for i in order], window=3)
    return out, sorted(ids), M


def test_read_matrix_and_long(dataset: tuple[Path, list[str], np.ndarray]) -> None:
    out, ids, M = dataset
    got_ids, D = read_matrix(out)
    assert got_ids == ids
    assert np.allclose(D, M, rtol=1e-12, atol=0)
    assert np.array_equal(D, D.T) and np.all(np.diag(D) == 0)
    long = read_long(out)
    assert list(long.columns) == ["query_id", "reference_id", "distance"]
    assert len(long) == len(ids) ** 2  # both halves and the diagonal
    assert not long.duplicated(["query_id", "reference_id"]).any()
    wide = long.pivot(index="query_id", columns="reference_id", values="distance")
    assert np.array_equal(wide.loc[ids, ids].to_numpy(), D)


def test_read_matrix_into_a_scratch_mapping_is_the_same(
        dataset: tuple[Path, list[str], np.ndarray], tmp_path: Path,
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Above the scratch threshold the matrix is memory-mapped (srbp.io.scratch): the same
    ids and bits, and the missing-pair check still names the first missing pair."""
    from srbp.dtw import store
    from srbp.io import scratch

    out, ids, _ = dataset
    _, plain = read_matrix(out)
    assert not scratch.is_mapped(plain)
    monkeypatch.setenv(scratch.SCRATCH_ENV, str(tmp_path))
    monkeypatch.setenv(scratch.MIN_BYTES_ENV, "0")
    got_ids, D = read_matrix(out)
    assert got_ids == ids and scratch.is_mapped(D) and np.array_equal(D, plain)
    A = np.zeros((600, 5))
    A[300, 2] = np.nan
    A[450, 0] = np.nan
    assert store._first_where(A, np.isnan) == (300, 2)
    assert store._first_where(np.zeros((600, 5)), np.isnan) is None


def test_read_matrix_streams_batches_of_a_compacted_part(
        tmp_path: Path, dataset, monkeypatch: pytest.MonkeyPatch) -> None:
    """One part file of every row (a compacted matrix, dictionary-encoded ids), read 7 rows
    at a time; plain-string ids and a null id (skipped) read the same way."""
    import pyarrow as pa

    from srbp.dtw import store

    out, ids, _ = dataset
    whole = pa.concat_tables([pq.read_table(f) for f in sorted(out.glob("*.parquet"))])
    one = tmp_path / "one"
    one.mkdir()
    pq.write_table(whole, one / "all.parquet", row_group_size=50)
    monkeypatch.setattr(store, "READ_BATCH_ROWS", 7)
    got_ids, D = read_matrix(one)
    assert got_ids == ids and np.array_equal(D, read_matrix(out)[1])
    plain = whole.cast(pa.schema([("query_id", pa.string()), ("reference_id", pa.string()),
                                  ("distance", pa.float64())]))
    extra = pa.table({"query_id": pa.array([None], pa.string()), "reference_id": [ids[0]],
                      "distance": [99.0]})
    two = tmp_path / "two"
    two.mkdir()
    pq.write_table(pa.concat_tables([plain, extra]), two / "all.parquet",
                   use_dictionary=False)
    assert np.array_equal(read_matrix(two)[1], D)
    pq.write_table(pa.concat_tables([plain, extra]), two / "all.parquet")
    assert np.array_equal(read_matrix(two)[1], D)


def test_schema_metadata(dataset: tuple[Path, list[str], np.ndarray]) -> None:
    out, _, _ = dataset
    files = sorted(out.glob("*.parquet"))
    assert len(files) == 6  # 3 blocks of 8 -> 3 diagonal + 3 off-diagonal tiles
    for f in files:
        meta = json.loads(pq.read_schema(f).metadata[b"srbp"])
        assert meta["feature_set"] == "jd" and meta["params_digest"] == "p1"
        assert meta["dtw_code_version"] == DTW_CODE_VERSION and meta["window"] == 3
    assert not list(out.parent.glob("*.partial"))  # staging moved into place
    assert not list(out.glob(".*tmp"))


def test_readers_without_loading_everything(dataset: tuple[Path, list[str], np.ndarray]) -> None:
    out, ids, M = dataset
    q = ids[4]
    row = duckdb.sql(
        f"select reference_id, distance from read_parquet('{out}/*.parquet') "
        f"where query_id = '{q}' order by reference_id"
    ).fetchall()
    assert [r[0] for r in row] == ids
    assert np.allclose([r[1] for r in row], M[4], rtol=1e-12, atol=0)
    lf = pl.scan_parquet(f"{out}/*.parquet").filter(pl.col("reference_id") == q)
    assert lf.select(pl.len()).collect().item() == len(ids)
    df = pd.read_parquet(out, filters=[("query_id", "==", q)])
    assert len(df) == len(ids) and set(df["reference_id"]) == set(ids)


def test_incomplete_matrix_detected(tmp_path: Path, dataset) -> None:
    out, _, _ = dataset
    broken = tmp_path / "broken"
    broken.mkdir()
    files = sorted(out.glob("*.parquet"))
    for f in files[1:]:
        (broken / f.name).write_bytes(f.read_bytes())
    with pytest.raises(ValueError, match="incomplete matrix"):
        read_matrix(broken)  # no manifest: the pairs of the missing part are missing
    (broken / "_manifest.json").write_bytes((out / "_manifest.json").read_bytes())
    with pytest.raises(ValueError, match=r"part \S+ listed in _manifest.json is missing"):
        read_matrix(broken)
    assert "is missing" in verify_matrix(broken) and verify_matrix(out) is None


def test_read_matrix_holds_one_row_group_not_the_file(tmp_path: Path) -> None:
    """A part file of many row groups is scattered a row group at a time, without the file's
    column chunks pre-buffered: Arrow's peak allocation while reading stays far below the
    file's size (with pyarrow's default pre-buffering it is about the file's size). Measured
    in a fresh interpreter, whose pool peak is this read's alone; read_matrix gives the
    values written."""
    import subprocess
    import sys

    import pyarrow as pa

    n = 400
    ids = [f"s{i:04d}" for i in range(n)]
    q, r = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    values = np.random.default_rng(0).random(n * n)
    table = pa.table({
        "query_id": pa.DictionaryArray.from_arrays(pa.array(q.ravel(), pa.int32()), ids),
        "reference_id": pa.DictionaryArray.from_arrays(pa.array(r.ravel(), pa.int32()), ids),
        "distance": values})
    (tmp_path / "m").mkdir()
    part = tmp_path / "m" / "all.parquet"
    pq.write_table(table, part, row_group_size=4096)
    probe = ("import sys, numpy as np, pyarrow as pa\n"
             "from srbp.dtw.store import _scatter_column\n"
             "D = np.full((400, 400), np.nan)\n"
             "ids = [f's{i:04d}' for i in range(400)]\n"
             "_scatter_column([sys.argv[1]], ids, 'distance', D)\n"
             "assert not np.isnan(D).any()\n"
             "print(pa.default_memory_pool().max_memory())\n")
    done = subprocess.run([sys.executable, "-c", probe, str(part)], check=True,
                          capture_output=True, text=True, cwd=Path(__file__).parents[2])
    peak = int(done.stdout.split()[-1])
    assert peak < part.stat().st_size / 4, (peak, part.stat().st_size)
    _, D = read_matrix(tmp_path / "m")
    assert np.array_equal(D.ravel(), values)
