"""Extraction of a group to Parquet: format, readers, determinism, schedulers, CLI."""

import argparse
import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from srbp.cli import main
from srbp.features import joint_distances, srbp
from srbp.features.command import register, run
from srbp.features.extract import extract_group
from srbp.features.featuresets import params_digest
from srbp.frames import write_frames
from srbp.io.parquet import column_descriptions, read_metadata

from .scenes import KINECT, captures

LENGTHS = [5, 3, 7, 4]
SRBP_LIMB = {"kind": "srbp", "level": "limb", "pairs": "inter", "step": 0.09}


def same_data(a: pa.Table, b: pa.Table) -> bool:
    """Equal names, ids, frames and values (bit for bit; NaN equal to NaN)."""
    return (
        a.column_names == b.column_names
        and a.column("sequence_id").to_pylist() == b.column("sequence_id").to_pylist()
        and a.column("frame").to_pylist() == b.column("frame").to_pylist()
        and np.array_equal(
            a.select(a.column_names[2:]).to_pandas().to_numpy(),
            b.select(b.column_names[2:]).to_pandas().to_numpy(),
            equal_nan=True,
        )
    )


@pytest.fixture(scope="module")
def group(tmp_path_factory):
    caps = captures(np.random.default_rng(20), LENGTHS)
    caps[2].positions[4, 1, 3] = np.nan  # one NaN frame
    path = tmp_path_factory.mktemp("frames") / "g01.parquet"
    write_frames(caps, path, KINECT)
    return path, caps


def test_round_trip_pandas_polars_duckdb(group, tmp_path):
    frames, caps = group
    out = tmp_path / "srbp_limb.parquet"
    res = extract_group(frames, out, "srbp_limb", SRBP_LIMB)
    assert (res.n_sequences, res.n_frames, res.n_features, res.n_nan_frames) == (4, 19, 36, 1)

    schema = pq.read_schema(out)
    assert schema.field("sequence_id").type == pa.dictionary(pa.int32(), pa.string())
    assert schema.field("frame").type == pa.int32()
    assert all(schema.field(c).type == pa.float64() for c in schema.names[2:])
    meta = read_metadata(out)
    assert meta["feature_set"] == "srbp_limb" and meta["kind"] == "srbp"
    assert meta["params"] == {"level": "limb", "pairs": "inter", "step": 0.09}
    assert meta["params_digest"] == params_digest(SRBP_LIMB) and meta["code_version"] == "1"
    assert meta["topology_digest"] == KINECT.digest and meta["n_nan_frames"] == 1
    assert meta["nan_frames"] == {caps[2].sequence_id: [4]} and "package_version" in meta
    assert "1/m" in column_descriptions(out)["A.r_arm~B.head"]

    import duckdb
    import pandas as pd
    import polars as pl

    df = pd.read_parquet(out)
    expected = np.concatenate([srbp(c.positions, KINECT)[0] for c in caps])
    np.testing.assert_array_equal(df.iloc[:, 2:].to_numpy(), expected)
    assert df["sequence_id"].astype(str).tolist() == [
        c.sequence_id for c, n in zip(caps, LENGTHS, strict=True) for _ in range(n)
    ]
    assert df["frame"].tolist() == [f for n in LENGTHS for f in range(n)]
    assert list(df.columns[2:]) == srbp(caps[0].positions, KINECT)[1]

    pdf = pl.read_parquet(out)
    assert pdf.shape == (19, 38)
    np.testing.assert_array_equal(pdf["A.r_arm~B.head"].to_numpy(), df["A.r_arm~B.head"])
    rows = duckdb.sql(
        f"SELECT count(*), count(DISTINCT sequence_id), max(frame) FROM '{out}'"
    ).fetchall()
    assert rows == [(19, 4, 6)]
    # (a WHERE isnan(...) filter is pruned by duckdb 2.0 on the NaN-less Parquet statistics)
    nan_rows = duckdb.sql(
        f"""SELECT list(frame) FILTER (WHERE isnan("A.head~B.head")) FROM '{out}'"""
    ).fetchall()
    assert nan_rows == [([4],)]


@pytest.mark.parametrize(
    "spec", [{"kind": "rp"}, {"kind": "jd"}, {"kind": "srbp", "level": "body"}]
)
def test_kinds_and_column_counts(group, tmp_path, spec):
    frames, caps = group
    res = extract_group(frames, tmp_path / "f.parquet", spec["kind"], spec)
    assert res.n_features == {"rp": 84, "jd": 435, "srbp": 196}[spec["kind"]]
    assert read_metadata(tmp_path / "f.parquet")["n_nan_frames"] == 1
    if spec["kind"] == "jd":
        got = pq.read_table(tmp_path / "f.parquet").to_pandas().iloc[:5, 2:].to_numpy()
        np.testing.assert_array_equal(got, joint_distances(caps[0].positions, KINECT)[0])


def test_deterministic_across_runs_and_schedulers(group, tmp_path):
    frames, _ = group
    runs = [
        dict(threads=1),
        dict(threads=1),
        dict(threads=2),
        dict(threads=2, scheduler="processes"),
        dict(threads=1, scheduler="synchronous"),
    ]
    tables = []
    for k, kw in enumerate(runs):
        out = tmp_path / f"run{k}.parquet"
        extract_group(frames, out, "srbp_body", {"kind": "srbp", "level": "body"}, **kw)
        tables.append(pq.read_table(out))
    for t in tables[1:]:
        assert same_data(t, tables[0])


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_distributed_local_cluster(group, tmp_path):
    distributed = pytest.importorskip("distributed")
    frames, _ = group
    inline = tmp_path / "inline.parquet"
    extract_group(frames, inline, "srbp_limb", SRBP_LIMB)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, dashboard_address=None, processes=True
    ) as cluster:
        out = tmp_path / "dist.parquet"
        res = extract_group(
            frames, out, "srbp_limb", SRBP_LIMB, scheduler=cluster.scheduler_address
        )
    assert res.scheduler.startswith("distributed")
    assert same_data(pq.read_table(out), pq.read_table(inline))


def test_cli_hook(group, tmp_path, capsys):
    frames, _ = group
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest="command"))
    out = tmp_path / "cli.parquet"
    args = parser.parse_args(
        [
            "features",
            "--frames",
            str(frames),
            "--out",
            str(out),
            "--name",
            "srbp_limb",
            "--spec",
            json.dumps(SRBP_LIMB),
            "--threads",
            "2",
            "--summary",
            str(tmp_path / "s.json"),
        ]
    )
    assert run(args) == 0
    assert read_metadata(out)["params_digest"] == params_digest(SRBP_LIMB)
    assert json.loads((tmp_path / "s.json").read_text())["n_frames"] == 19
    out2 = tmp_path / "cli2.parquet"
    argv = [
        "features",
        "--frames",
        str(frames),
        "--out",
        str(out2),
        "--kind",
        "srbp",
        "--level",
        "limb",
        "--step",
        "0.09",
    ]
    assert main(argv) == 0
    # same features; metadata differs only in the feature-set name (default: the kind)
    assert same_data(pq.read_table(out2), pq.read_table(out))
    assert read_metadata(out2)["feature_set"] == "srbp"
    bad = ["features", "--frames", str(frames), "--out", str(out2), "--kind", "rp", "--step", "1"]
    assert main(bad) == 2
    assert "takes no step" in capsys.readouterr().err


def test_cli_velocity_out_dir_and_spec_forms(group, tmp_path):
    """``--kind jd --velocity`` equals the velocity spec; ``--out-dir`` names files by group;
    ``--spec`` takes JSON, YAML and KEY=VALUE words alike."""
    frames, _ = group
    by_kind = tmp_path / "kind"
    assert main(["features", "--frames", str(frames), "--out-dir", str(by_kind), "--kind", "jd",
                 "--velocity", "--name", "jd_vel"]) == 0
    written = by_kind / frames.name
    assert written.is_file()
    assert read_metadata(written)["params_digest"] == params_digest(
        {"kind": "jd", "velocity": True})
    for k, spec in enumerate((['{"kind": "jd", "velocity": true}'], ["{kind: jd, velocity: true}"],
                              ["kind=jd", "velocity=true"])):
        out = tmp_path / f"spec{k}.parquet"
        assert main(["features", "--frames", str(frames), "--out", str(out), "--name", "jd_vel",
                     "--spec", *spec]) == 0
        assert same_data(pq.read_table(out), pq.read_table(written))


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_scheduler_without_worker_fails_in_bounded_time(group, tmp_path, monkeypatch, capsys):
    distributed = pytest.importorskip("distributed")
    frames, _ = group
    monkeypatch.setenv("SRBP_SCHEDULER_TIMEOUT", "2")
    out = tmp_path / "never.parquet"
    with distributed.LocalCluster(n_workers=0, processes=False,
                                  dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert main(["features", "--frames", str(frames), "--out", str(out), "--kind", "jd",
                     "--scheduler", address]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == (f"srbp features: error: scheduler {address}: no worker joined within "
                       f"2 s; start one with `dask worker {address}` (SRBP_SCHEDULER_TIMEOUT "
                       "sets the wait)")
    assert not out.exists()
