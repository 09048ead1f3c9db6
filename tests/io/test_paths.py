"""Paths as outputs record them (srbp.io.paths): relative to the results folder."""

from __future__ import annotations

from pathlib import Path

from srbp.io.paths import recorded, recorded_one


def test_paths_are_recorded_relative_to_the_common_folder(tmp_path: Path, monkeypatch) -> None:
    res = tmp_path / "res with space"
    out = res / "eval" / "sbu" / "jd" / "metrics.json"
    inputs = [res / "index" / "sbu.parquet", res / "dtw" / "sbu" / "jd"]
    assert recorded(inputs, [out]) == ["index/sbu.parquet", "dtw/sbu/jd"]
    # the same when given relative to the working directory
    monkeypatch.chdir(tmp_path)
    rel = [Path("res with space/index/sbu.parquet"), Path("res with space/dtw/sbu/jd")]
    assert recorded(rel, [Path("res with space/eval/sbu/jd/metrics.json")]) == [
        "index/sbu.parquet", "dtw/sbu/jd"]
    # nothing in common but the file-system root: as given
    assert recorded_one("/elsewhere/data.txt", [out]) == "/elsewhere/data.txt"
