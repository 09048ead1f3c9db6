"""Concurrent writers of one matrix, and damaged cache entries (real ``srbp dtw`` processes)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from srbp import cli
from srbp.dtw import distance_matrix
from srbp.dtw.store import read_manifest, read_matrix, verify_matrix
from tests.dtw.conftest import printed_summary, walks, write_features

N = 48


@pytest.fixture
def features(tmp_path: Path) -> tuple[Path, dict[str, np.ndarray]]:
    rng = np.random.default_rng(11)
    seqs = {f"g/{k:03d}": x for k, x in enumerate(walks(rng, N, 6, lo=20, hi=40))}
    return write_features(tmp_path / "f.parquet", seqs), seqs


def _dtw_args(feat: Path, out: Path, cache: Path | None, tile: int = 8) -> list[str]:
    args = ["dtw", "--features", str(feat), "--out", str(out), "--tile-size", str(tile),
            "--name", "jd"]
    return args + (["--cache", str(cache)] if cache is not None else [])


def _spawn(args: list[str], log: Path) -> subprocess.Popen:
    fh = open(log, "w")  # noqa: SIM115 (closed when the process is waited for)
    return subprocess.Popen([sys.executable, "-m", "srbp.cli", *args], stdout=fh,
                            stderr=subprocess.STDOUT)


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
@pytest.mark.parametrize("with_cache", [False, True])
def test_two_writers_of_one_matrix_both_leave_it_complete(
    tmp_path: Path, features, with_cache: bool
) -> None:
    feat, seqs = features
    expected = distance_matrix([seqs[k] for k in sorted(seqs)])
    out, cache = tmp_path / "m", (tmp_path / "cache" if with_cache else None)
    for trial in range(2):
        procs = [_spawn(_dtw_args(feat, out, cache), tmp_path / f"log{trial}{k}")
                 for k in range(2)]
        codes = [p.wait(timeout=300) for p in procs]
        logs = [(tmp_path / f"log{trial}{k}").read_text() for k in range(2)]
        assert codes == [0, 0], logs
        assert verify_matrix(out) is None
        ids, D = read_matrix(out)
        assert ids == sorted(seqs)
        np.testing.assert_allclose(D, expected, rtol=1e-9)
        assert not out.with_name(out.name + ".partial").exists()
        if cache is not None:
            assert verify_matrix(cache) is None
            np.testing.assert_array_equal(read_matrix(cache)[1], D)


def test_damaged_cache_entry_is_recomputed_with_a_log_line(
    tmp_path: Path, features, capsys, caplog: pytest.LogCaptureFixture
) -> None:
    feat, seqs = features
    cache = tmp_path / "cache"
    assert cli.main([*_dtw_args(feat, tmp_path / "a", cache), "--quiet"]) == 0
    full = printed_summary(capsys)["evaluations"]
    assert full == N * (N - 1) // 2
    # a part listed in the cache's manifest disappears (as a concurrent writer once did)
    man = read_manifest(cache)
    (cache / man["parts"][3]).unlink()
    assert "is missing" in verify_matrix(cache)
    assert cli.main([*_dtw_args(feat, tmp_path / "b", cache), "--quiet"]) == 0
    second = printed_summary(capsys)
    assert second["evaluations"] == full and second["pairs_reused"] == 0
    assert "damaged" in second["reuse"]
    assert any("is damaged" in r.getMessage() and "missing" in r.getMessage()
               for r in caplog.records)
    assert verify_matrix(tmp_path / "b") is None and verify_matrix(cache) is None
    # a part whose row count differs from the recorded one
    man = read_manifest(cache)
    name = man["parts"][0]
    man["part_rows"][name] += 1
    (cache / "_manifest.json").write_text(json.dumps(man))
    assert f"part {name} has" in verify_matrix(cache)
    assert cli.main([*_dtw_args(feat, tmp_path / "c", cache), "--quiet"]) == 0
    assert printed_summary(capsys)["evaluations"] == full
    ids, D = read_matrix(tmp_path / "c")
    np.testing.assert_allclose(D, distance_matrix([seqs[k] for k in ids]), rtol=1e-9)
