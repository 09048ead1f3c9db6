"""People unordered through the tiled store: tiles, stored permutations, incremental reuse
under the protocol's key, the distributed path and ``srbp dtw --people``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from srbp import cli
from srbp.dtw import distance_matrix
from srbp.dtw.people import people_protocol
from srbp.dtw.store import matrix_people, read_long, read_matrix, read_permutations
from srbp.dtw.tiles import MatrixKey, compute_matrix_dataset
from srbp.features.relations import srbp_columns
from srbp.topology import load
from tests.dtw.conftest import walks, write_features

KINECT = load("kinect15")
COLS = srbp_columns(KINECT, ("A", "B"), "limb", "all")  # 36 inter + 30 intra columns
PERMS, PEOPLE = people_protocol([COLS], "unordered")
KEY = MatrixKey("srbp_limb_all", "p1", None, people=PEOPLE)


@pytest.fixture(scope="module")
def data() -> tuple[list[str], list[np.ndarray]]:
    rng = np.random.default_rng(11)
    seqs = walks(rng, 24, len(COLS), 5, 18)
    seqs[7] = np.ascontiguousarray(seqs[3][:, PERMS[1]])  # a people-swapped copy
    return [f"s{i:02d}" for i in range(24)], seqs


def test_tiled_unordered_equals_in_memory(tmp_path: Path, data) -> None:
    ids, seqs = data
    res = compute_matrix_dataset(ids, seqs, tmp_path / "m", KEY, tile_size=5, n_jobs=2,
                                 perms=PERMS)
    got, D = read_matrix(tmp_path / "m")
    ref, W = distance_matrix(seqs, perms=PERMS, return_permutation=True)
    assert got == ids and res.evaluations == 24 * 23 // 2
    assert np.allclose(D, ref, rtol=1e-12, atol=0)
    pids, PW, roles = read_permutations(tmp_path / "m")
    assert pids == ids and roles == [["A", "B"], ["B", "A"]]
    assert np.array_equal(PW, W) and PW[3, 7] == 1 and PW[7, 3] == 1
    assert matrix_people(tmp_path / "m") == "unordered"
    long = read_long(tmp_path / "m")
    assert list(long.columns) == ["query_id", "reference_id", "distance", "permutation"]
    meta = json.loads(pq.read_schema(next((tmp_path / "m").glob("*.parquet"))).metadata[b"srbp"])
    assert meta["people"]["permutations"] == [["A", "B"], ["B", "A"]]
    # ordered matrices keep the three columns of earlier versions
    compute_matrix_dataset(ids, seqs, tmp_path / "o", MatrixKey("srbp_limb_all", "p1"))
    assert pq.read_schema(next((tmp_path / "o").glob("*.parquet"))).names == [
        "query_id", "reference_id", "distance"]
    assert matrix_people(tmp_path / "o") == "ordered"
    with pytest.raises(ValueError, match="file order"):
        read_permutations(tmp_path / "o")


def test_incremental_reuse_keyed_by_protocol(tmp_path: Path, data) -> None:
    ids, seqs = data
    n = 18
    compute_matrix_dataset(ids[:n], seqs[:n], tmp_path / "a", KEY, tile_size=4, perms=PERMS)
    res = compute_matrix_dataset(ids, seqs, tmp_path / "b", KEY, tile_size=4, perms=PERMS,
                                 previous=tmp_path / "a", max_parts=4)
    assert res.pairs_reused == n * (n - 1) // 2
    assert res.evaluations == 24 * 23 // 2 - n * (n - 1) // 2  # k x (N + k) new pairs only
    ref, W = distance_matrix(seqs, perms=PERMS, return_permutation=True)
    assert np.allclose(read_matrix(tmp_path / "b")[1], ref, rtol=1e-12, atol=0)
    assert np.array_equal(read_permutations(tmp_path / "b")[1], W)  # through compaction too
    assert res.compacted
    # an ordered matrix of the same features is never reused for the unordered one
    compute_matrix_dataset(ids[:n], seqs[:n], tmp_path / "o", MatrixKey("srbp_limb_all", "p1"))
    res2 = compute_matrix_dataset(ids, seqs, tmp_path / "c", KEY, perms=PERMS,
                                  previous=tmp_path / "o")
    assert res2.pairs_reused == 0 and "different key" in res2.reuse_note
    with pytest.raises(ValueError, match="go together"):
        compute_matrix_dataset(ids, seqs, tmp_path / "d", KEY)


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_distributed_unordered(tmp_path: Path, data) -> None:
    distributed = pytest.importorskip("distributed")
    ids, seqs = data
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        compute_matrix_dataset(ids, seqs, tmp_path / "m", KEY, tile_size=8, perms=PERMS,
                               scheduler=cluster.scheduler_address)
    ref, W = distance_matrix(seqs, perms=PERMS, return_permutation=True)
    assert np.allclose(read_matrix(tmp_path / "m")[1], ref, rtol=1e-12, atol=0)
    assert np.array_equal(read_permutations(tmp_path / "m")[1], W)


def test_cli_people_unordered_joined_blocks(tmp_path: Path, capsys) -> None:
    rng = np.random.default_rng(4)
    rp = [f"{p}.{b}.{a}" for p in "AB" for b in ("neck-head", "torso-neck") for a in "xyz"]
    vel = [f"d({c})" for c in COLS]
    a = walks(rng, 8, len(rp), 5, 12)
    b = [rng.normal(size=(len(x), len(vel))) for x in a]
    ids = [f"g/{k}" for k in range(8)]
    fa = write_features(tmp_path / "rp.parquet", dict(zip(ids, a, strict=True)), "rp", "da",
                        columns=rp)
    fb = write_features(tmp_path / "v.parquet", dict(zip(ids, b, strict=True)), "srbp_vel",
                        "db", columns=vel)
    out = tmp_path / "m"
    argv = ["dtw", "--features", str(fa), "--features", str(fb), "--out", str(out),
            "--people", "unordered", "--scales", "1", "0.5", "--quiet",
            "--cache", str(tmp_path / "cache")]
    assert cli.main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["people"]["people"] == "unordered"
    perms, _ = people_protocol([rp, vel], "unordered")
    joined = [np.hstack([x, 0.5 * y]) for x, y in zip(a, b, strict=True)]
    ref = distance_matrix(joined, perms=perms)
    assert np.allclose(read_matrix(out)[1], ref, rtol=1e-12, atol=0)
    # rerun from the cache: nothing recomputed; the ordered protocol does not reuse it
    assert cli.main(argv) == 0
    assert json.loads(capsys.readouterr().out)["evaluations"] == 0
    argv_o = [x for x in argv if x not in ("--people", "unordered")]
    assert cli.main(argv_o) == 0
    assert json.loads(capsys.readouterr().out)["evaluations"] == 8 * 7 // 2
    assert matrix_people(out) == "ordered"


def test_cli_people_errors(tmp_path: Path, capsys) -> None:
    f = write_features(tmp_path / "g.parquet", {"x": np.zeros((3, 2)), "y": np.ones((4, 2))},
                       columns=["A.head~B.neck", "A.head~A.neck"])
    code = cli.main(["dtw", "--features", str(f), "--out", str(tmp_path / "m"), "--quiet",
                     "--people", "unordered"])
    err = capsys.readouterr().err
    assert code == 2 and "g.parquet" in err and "no counterpart" in err
    assert not (tmp_path / "m").exists()
    with pytest.raises(SystemExit):
        cli.main(["dtw", "--features", str(f), "--out", str(tmp_path / "m"),
                  "--people", "A,B/B"])


def test_tile_layout_never_changes_an_unordered_distance(tmp_path: Path) -> None:
    """People unordered, like file order: every tile side that is a multiple of 32 (and
    auto) gives the in-memory matrix and its winning permutations bit for bit, on features
    wide enough (JD-like: 2 x 210 inter- plus intra-person values) that BLAS products of other
    shapes differ in the last bit."""
    rng = np.random.default_rng(5)
    cols = [f"A.j{i}~B.j{k}" for i in range(12) for k in range(12)] + [
        f"{p}.j{i}~{p}.j{k}" for p in "AB" for i in range(12) for k in range(i + 1, 12)]
    perms, people = people_protocol([cols], "unordered")
    key = MatrixKey("jd_like", "p1", None, people=people)
    seqs = walks(rng, 70, len(cols), 5, 30)
    ids = [f"s{i:02d}" for i in range(70)]
    ref, W = distance_matrix(seqs, perms=perms, return_permutation=True)
    for size in (32, 64, 256, "auto"):
        compute_matrix_dataset(ids, seqs, tmp_path / f"m{size}", key, tile_size=size,
                               n_jobs=3 if size == "auto" else 1, perms=perms, progress=False)
        got_ids, D = read_matrix(tmp_path / f"m{size}")
        assert got_ids == ids
        assert np.array_equal(D, ref), size
        assert np.array_equal(read_permutations(tmp_path / f"m{size}")[1], W), size
