"""Tiled computation (threads and distributed), incremental reuse, resume and the CLI hook."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from srbp.dtw import distance_matrix
from srbp.dtw.command import register, run
from srbp.dtw.store import read_manifest, read_matrix, verify_matrix
from srbp.dtw.tiles import MatrixKey, compute_matrix_dataset, plan_tiles
from tests.dtw.conftest import walks, write_features

KEY = MatrixKey("jd", "p1", None)


@pytest.fixture(scope="module")
def data() -> tuple[list[str], list[np.ndarray]]:
    rng = np.random.default_rng(9)
    seqs = walks(rng, 30, 5, 5, 20)
    return [f"s{i:02d}" for i in range(30)], seqs


def pairs(n: int) -> int:
    return n * (n - 1) // 2


@pytest.mark.parametrize(("n_old", "n_new", "size"), [(0, 10, 3), (7, 5, 2), (9, 1, 4)])
def test_plan_covers_each_new_pair_once(n_old: int, n_new: int, size: int) -> None:
    seen: list[tuple[int, int]] = []
    for t in plan_tiles(n_old, n_new, size):
        for i in t.rows:
            for j in t.cols:
                if t.symmetric and i >= j:
                    continue
                seen.append((min(i, j), max(i, j)))
    n = n_old + n_new
    expect = {(i, j) for i in range(n) for j in range(i + 1, n) if j >= n_old}
    assert len(seen) == len(set(seen)) and set(seen) == expect


def test_tiled_equals_in_memory(tmp_path: Path, data) -> None:
    ids, seqs = data
    res = compute_matrix_dataset(ids, seqs, tmp_path / "m", KEY, tile_size=7, n_jobs=2)
    got_ids, D = read_matrix(tmp_path / "m")
    assert got_ids == ids
    assert res.evaluations == pairs(30)
    assert res.tiles_total == 5 * 6 // 2  # 5 blocks (7,7,7,7,2)
    assert np.allclose(D, distance_matrix(seqs), rtol=1e-12, atol=0)


def test_incremental_computes_only_new_pairs(tmp_path: Path, data) -> None:
    ids, seqs = data
    n, k = 22, 8
    first = compute_matrix_dataset(ids[:n], seqs[:n], tmp_path / "a", KEY, tile_size=6)
    assert first.evaluations == pairs(n)
    res = compute_matrix_dataset(
        ids, seqs, tmp_path / "b", KEY, tile_size=6, previous=tmp_path / "a"
    )
    assert res.evaluations == k * n + pairs(k)  # the k x (N + k) new distances, once each
    assert res.pairs_reused == pairs(n)
    _, D = read_matrix(tmp_path / "b")
    assert np.allclose(D, distance_matrix(seqs), rtol=1e-12, atol=0)

    # in place (previous == out), with one old id dropped and one new id added
    keep = ids[1:]
    res2 = compute_matrix_dataset(
        keep, seqs[1:], tmp_path / "b", KEY, tile_size=6, previous=tmp_path / "b"
    )
    assert res2.evaluations == 0
    got, D2 = read_matrix(tmp_path / "b")
    assert got == keep
    assert np.allclose(D2, distance_matrix(seqs[1:]), rtol=1e-12, atol=0)


def test_many_incremental_runs_are_compacted(tmp_path: Path, data) -> None:
    ids, seqs = data
    out = tmp_path / "m"
    n_parts = []
    for n in range(10, 31, 4):  # six runs, each adding 4 sequences
        res = compute_matrix_dataset(ids[:n], seqs[:n], out, KEY, tile_size=3,
                                     previous=out if out.exists() else None, max_parts=12)
        assert res.evaluations == (pairs(n) if n == 10 else 4 * (n - 4) + pairs(4))
        n_parts.append(len(list(out.glob("*.parquet"))))
        got, D = read_matrix(out)
        assert got == sorted(ids[:n])
        assert np.allclose(D, distance_matrix(seqs[:n]), rtol=1e-12, atol=0)
    assert max(n_parts) <= 12 and any(r == 1 for r in n_parts)  # merged into one file
    assert res.compacted or n_parts[-1] <= 12
    meta = pq.read_schema(next(out.glob("*.parquet"))).metadata
    assert b"srbp" in meta


@pytest.mark.parametrize(
    "other",
    [
        MatrixKey("jd", "p2", None),  # feature parameters changed
        MatrixKey("jd", "p1", 3),  # window changed
        MatrixKey("jd", "p1", None, dtw_code_version="older"),  # kernel changed
    ],
)
def test_no_reuse_under_another_key(tmp_path: Path, data, other: MatrixKey) -> None:
    ids, seqs = data
    compute_matrix_dataset(ids[:20], seqs[:20], tmp_path / "a", other, tile_size=8)
    res = compute_matrix_dataset(
        ids[:25], seqs[:25], tmp_path / "b", KEY, tile_size=8, previous=tmp_path / "a"
    )
    assert res.evaluations == pairs(25) and res.pairs_reused == 0
    assert "different key" in res.reuse_note


def test_resume_skips_finished_tiles(tmp_path: Path, data) -> None:
    ids, seqs = data
    out = tmp_path / "m"
    compute_matrix_dataset(ids, seqs, out, KEY, tile_size=10)
    # simulate an interrupted run: staging dir holding two finished tiles, no manifest
    staging = tmp_path / "m.partial"
    staging.mkdir()
    finished = sorted(out.glob("tile-*.parquet"))[:2]
    digests = read_manifest(out)["part_sha256"]
    for f in finished:  # a finished tile is sealed with its digest when written
        (staging / f.name).write_bytes(f.read_bytes())
        (staging / f"{f.name}.sha256").write_text(digests[f.name] + "\n")
    res = compute_matrix_dataset(ids, seqs, out, KEY, tile_size=10)
    assert res.tiles_resumed == 2 and res.tiles_total == 6
    _, D = read_matrix(out)
    assert np.allclose(D, distance_matrix(seqs), rtol=1e-12, atol=0)
    assert res.evaluations < pairs(30)
    assert not list(out.glob("*.sha256"))  # the manifest holds the digests


@pytest.mark.parametrize("damage", ["modified", "truncated", "unsealed"])
def test_resume_recomputes_a_damaged_tile(tmp_path: Path, data, damage: str, caplog) -> None:
    """A staged tile edited in place (distances halved), truncated, or without its seal is
    recomputed with one log line, never resumed as is nor an ArrowInvalid traceback."""
    ids, seqs = data
    out = tmp_path / "m"
    compute_matrix_dataset(ids, seqs, out, KEY, tile_size=10)
    _, fresh = read_matrix(out)
    digests = read_manifest(out)["part_sha256"]
    staging = tmp_path / "m.partial"
    staging.mkdir()
    f = sorted(out.glob("tile-*.parquet"))[0]
    target = staging / f.name
    target.write_bytes(f.read_bytes())
    (staging / f"{f.name}.sha256").write_text(digests[f.name] + "\n")
    if damage == "modified":
        t = pq.read_table(target)
        i = t.schema.get_field_index("distance")
        t = t.set_column(i, "distance", pa.array(t["distance"].to_numpy() / 2))
        pq.write_table(t, target)
    elif damage == "truncated":
        target.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    else:
        (staging / f"{f.name}.sha256").unlink()
    res = compute_matrix_dataset(ids, seqs, out, KEY, tile_size=10)
    assert res.tiles_resumed == 0
    _, D = read_matrix(out)
    assert np.array_equal(D, fresh)
    assert any("does not match its recorded digest" in r.getMessage() for r in caplog.records)


def test_edited_stored_matrix_is_not_reused(tmp_path: Path, data, caplog) -> None:
    """Halving the distances of a stored (compacted) matrix part in place: verify_matrix
    refuses it (digest), and a matrix built on it as previous is recomputed bit-identically; a
    manifest without digests is a one-line reason, not a traceback."""
    ids, seqs = data
    prev = tmp_path / "prev"
    compute_matrix_dataset(ids, seqs, prev, KEY, tile_size=10, max_parts=1)
    _, fresh = read_matrix(prev)
    (part,) = prev.glob("compacted-*.parquet")
    t = pq.read_table(part)
    i = t.schema.get_field_index("distance")
    pq.write_table(t.set_column(i, "distance", pa.array(t["distance"].to_numpy() / 2)), part)
    assert "does not match the digest" in verify_matrix(prev)
    res = compute_matrix_dataset(ids, seqs, tmp_path / "new", KEY, tile_size=10, previous=prev)
    assert res.pairs_reused == 0 and "damaged" in res.reuse_note
    assert np.array_equal(read_matrix(tmp_path / "new")[1], fresh)
    man = json.loads((prev / "_manifest.json").read_text())
    del man["part_sha256"]
    (prev / "_manifest.json").write_text(json.dumps(man))
    assert verify_matrix(prev) == "_manifest.json records no digest of its parts (recompute)"


def test_blocks_are_views_of_the_packed_frames(data) -> None:
    """A tile's block of consecutive sequences shares the packed frames (no copy per matrix);
    any other selection is a copy with the same values."""
    from srbp.dtw.matrix import pack
    from srbp.dtw.tiles import _block_data

    ids, seqs = data
    packed = pack(seqs)
    frames, offsets, names = _block_data(packed, np.arange(3, 9), ids)
    assert np.shares_memory(frames, packed.frames) and names == list(ids[3:9])
    np.testing.assert_array_equal(frames, np.concatenate(seqs[3:9]))
    assert offsets.tolist() == np.concatenate([[0], np.cumsum([len(s) for s in seqs[3:9]])]
                                              ).tolist()
    copy, _, _ = _block_data(packed, np.array([1, 4]), ids)
    assert not np.shares_memory(copy, packed.frames)
    np.testing.assert_array_equal(copy, np.concatenate([seqs[1], seqs[4]]))


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_distributed_local_cluster(tmp_path: Path, data) -> None:
    distributed = pytest.importorskip("distributed")
    ids, seqs = data
    ids, seqs = ids[:16], seqs[:16]
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        res = compute_matrix_dataset(
            ids, seqs, tmp_path / "m", KEY, tile_size=5, scheduler=cluster.scheduler_address
        )
        workers = client.run(lambda: __import__("os").getpid())
    assert len(set(workers.values())) == 2
    assert res.evaluations == pairs(16)
    _, D = read_matrix(tmp_path / "m")
    assert np.allclose(D, distance_matrix(seqs), rtol=1e-12, atol=0)


def test_cli_hook(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rng = np.random.default_rng(2)
    seqs = walks(rng, 9, 4, 5, 15)
    nan_seq = np.full((3, 4), np.nan)
    f1 = write_features(tmp_path / "g1.parquet", {f"a{i}": s for i, s in enumerate(seqs[:5])})
    f2 = write_features(
        tmp_path / "g2.parquet", {**{f"b{i}": s for i, s in enumerate(seqs[5:])}, "bad": nan_seq}
    )
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest="command"))
    out = tmp_path / "dtw"
    argv = ["dtw", "--features", str(f1), str(f2), "--out", str(out), "--window", "3"]
    argv += ["--threads", "2", "--tile-size", "4", "--summary", str(tmp_path / "s.json")]
    assert run(parser.parse_args(argv)) == 0
    captured = capsys.readouterr()
    assert "tiles 6/6" in captured.err and "pairs/s" in captured.err
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["excluded"].keys() == {"bad"} and summary["sequences"] == 9
    assert summary["evaluations"] == pairs(9) and summary["window"] == 3
    ids, D = read_matrix(out)
    assert ids == [f"a{i}" for i in range(5)] + [f"b{i}" for i in range(4)]
    assert np.allclose(D, distance_matrix(seqs, window=3), rtol=1e-12, atol=0)
    # second run with --previous and the same features: nothing recomputed
    argv2 = ["dtw", "--features", str(f1), str(f2), "--out", str(out), "--window", "3"]
    assert run(parser.parse_args([*argv2, "--previous", str(out), "--quiet"])) == 0
    assert json.loads(capsys.readouterr().out)["evaluations"] == 0


def test_cli_main_dispatches_dtw(tmp_path: Path) -> None:
    from srbp import cli

    f = write_features(tmp_path / "g.parquet", {"x": np.zeros((3, 2)), "y": np.ones((4, 2))})
    code = cli.main(["dtw", "--features", str(f), "--out", str(tmp_path / "m"), "--quiet"])
    assert code == 0
    ids, D = read_matrix(tmp_path / "m")
    assert ids == ["x", "y"] and D[0, 1] == pytest.approx(np.sqrt(8.0))  # 4 frames x 2 dims


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_concurrent_jobs_on_one_cluster_keep_their_own_tiles(tmp_path: Path, data) -> None:
    """Two ``srbp dtw`` processes at the same time on one distributed scheduler (as two
    Snakemake jobs with ``dask_scheduler`` set) must not share task keys: each writes its own
    tiles (shared keys once handed one job's tile to the other, whose matrix lost it)."""
    import subprocess
    import sys

    distributed = pytest.importorskip("distributed")
    ids, seqs = data
    jobs = []
    for name, scale in (("a", 1.0), ("b", 2.0)):
        feats = write_features(tmp_path / f"{name}.parquet",
                               {i: scale * s + 1.0 for i, s in zip(ids, seqs, strict=True)},
                               feature_set=name)
        jobs.append((feats, tmp_path / f"m_{name}", [scale * s + 1.0 for s in seqs]))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        procs = [subprocess.Popen([sys.executable, "-m", "srbp.cli", "dtw", "--features",
                                   str(f), "--out", str(out), "--tile-size", "10",
                                   "--scheduler", cluster.scheduler_address],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for f, out, _ in jobs]
        results = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], results
    for _, out, s in jobs:
        _, D = read_matrix(out)
        assert np.allclose(D, distance_matrix(s), rtol=1e-12, atol=0)


def test_tile_layout_never_changes_a_distance(tmp_path: Path) -> None:
    """Bit-identical matrices for every tile side that is a multiple of 32 (and auto), on
    high-dimensional features (JD-like, 435 values), where BLAS products of other shapes
    differ in the last bit."""
    rng = np.random.default_rng(4)
    seqs = walks(rng, 70, 435, 5, 30)
    ids = [f"s{i:02d}" for i in range(70)]
    mats = []
    for size in (256, 32, 64, "auto"):
        compute_matrix_dataset(ids, seqs, tmp_path / f"m{size}", KEY, tile_size=size,
                               n_jobs=3 if size == "auto" else 1, progress=False)
        mats.append(read_matrix(tmp_path / f"m{size}"))
    for got_ids, D in mats[1:]:
        assert got_ids == mats[0][0]
        assert np.array_equal(D, mats[0][1])
    assert np.array_equal(distance_matrix(seqs), mats[0][1])  # in memory: the same bits


@pytest.mark.parametrize(("n", "workers", "side"), [
    (80, 1, 256), (282, 1, 256), (5000, 1, 256),  # one thread: as large as allowed
    (282, 2, 64), (282, 8, 32),                   # 5 blocks = 15 tiles, 9 blocks = 45 tiles
    (80, 2, 32), (10, 16, 32), (5000, 64, 224),   # 23 blocks = 276 tiles
])
def test_auto_tile_size(n: int, workers: int, side: int) -> None:
    from srbp.dtw.tiles import auto_tile_size

    assert auto_tile_size(n, workers) == side


def test_auto_tiles_give_every_worker_work(tmp_path: Path, data, capsys) -> None:
    ids, seqs = data
    res = compute_matrix_dataset(ids, seqs, tmp_path / "m", KEY, tile_size="auto", n_jobs=1)
    assert res.tiles_total == 1 and res.tile_size == 256
    res = compute_matrix_dataset(ids, seqs, tmp_path / "m2", KEY, tile_size="auto", n_jobs=2)
    assert res.tile_size == 32 and res.tiles_total == 1  # 30 sequences: one block of 32
    assert "on local threads x2" in capsys.readouterr().err


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_scheduler_without_worker_fails_in_bounded_time(tmp_path: Path, data, monkeypatch
                                                       ) -> None:
    """A scheduler with no worker: one line naming it after SRBP_SCHEDULER_TIMEOUT, no hang."""
    distributed = pytest.importorskip("distributed")
    from srbp.errors import SchedulerError

    ids, seqs = data
    monkeypatch.setenv("SRBP_SCHEDULER_TIMEOUT", "2")
    with distributed.LocalCluster(n_workers=0, processes=False,
                                  dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        with pytest.raises(SchedulerError, match=f"scheduler {address}: no worker joined "
                           "within 2 s"):
            compute_matrix_dataset(ids, seqs, tmp_path / "m", KEY, scheduler=address)
