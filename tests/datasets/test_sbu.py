"""SBU reader: the real release, and every malformed-input case of the foundation issue."""

from __future__ import annotations

import logging
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from srbp.datasets import sbu
from srbp.errors import CaptureError
from srbp.topology import load

SEQ = Path("s01s02/01/001/skeleton_pos.txt")


def _lines(path: Path) -> list[str]:
    return path.read_text().splitlines()


def _write(path: Path, lines: list[str], end: str = "\n") -> None:
    path.write_text("\n".join(lines) + end)


def test_real_release_counts_labels_folds(sbu_root: Path) -> None:
    groups = sbu.groups(sbu_root)
    assert len(groups) == 21
    caps = [c for g in groups for c in sbu.read_group(sbu_root / g)]
    assert len(caps) == 282
    assert sum(c.n_frames for c in caps) == 6822
    assert all(10 <= c.n_frames <= 46 for c in caps)
    counts = Counter(c.label for c in caps)
    assert [counts[name] for name in sbu.CLASS_FOLDERS.values()] == [42, 43, 40, 41, 18, 21, 39, 38]
    folds = sbu.fold_map()
    assert set(folds) == set(groups)
    assert sorted(Counter(folds.values()).values()) == [4, 4, 4, 4, 5]
    assert all(c.participants == sbu.participants(c.group) for c in caps)
    assert not any(c.repairs for c in caps)


def test_real_release_metric_bones(sbu_root: Path) -> None:
    topo = load("kinect15")
    caps = [c for g in sbu.groups(sbu_root) for c in sbu.read_group(sbu_root / g)]
    pos = np.concatenate([c.positions for c in caps]).astype(np.float64)

    def median_length(a: str, b: str) -> float:
        ia, ib = topo.joint_index(a), topo.joint_index(b)
        return float(np.median(np.linalg.norm(pos[:, :, ia] - pos[:, :, ib], axis=-1)))

    assert 0.15 <= median_length("neck", "head") <= 0.30
    assert 0.35 <= median_length("l_hip", "l_knee") <= 0.50
    assert 0.35 <= median_length("r_hip", "r_knee") <= 0.50
    # Y is up: the head is above the feet in (almost) every frame
    head_y = pos[:, :, topo.joint_index("head"), 1]
    foot_y = pos[:, :, topo.joint_index("l_foot"), 1]
    assert np.mean(head_y > foot_y) > 0.99


def test_conversion_formula() -> None:
    raw = np.array([[0.5, 0.5, 7.8125], [0.0, 0.0, 0.0]])
    m = sbu.to_metres(raw)
    np.testing.assert_allclose(m, [[0.0, 0.0, 10.0], [1.28, 0.96, 0.0]])


def _expect(mini_release: Path, match: str, line: int | None = None) -> CaptureError:
    with pytest.raises(CaptureError, match=match) as info:
        sbu.read_group(mini_release / "s01s02")
    err = info.value
    if line is not None:
        assert err.line == line
        assert f"{SEQ.name}:{line}: " in str(err)
    return err


def test_wrong_column_count(mini_release: Path) -> None:
    path = mini_release / SEQ
    lines = _lines(path)
    lines[4] = lines[4] + ",0.5"
    _write(path, lines)
    err = _expect(mini_release, "expected 91 comma-separated values, found 92", line=5)
    assert err.path == str(path)


def test_non_numeric_value(mini_release: Path) -> None:
    path = mini_release / SEQ
    lines = _lines(path)
    parts = lines[2].split(",")
    parts[7] = "abc"
    lines[2] = ",".join(parts)
    _write(path, lines)
    _expect(mini_release, r"value 8 is not a number: 'abc'", line=3)


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "NaN"])
def test_nan_or_inf(mini_release: Path, bad: str) -> None:
    path = mini_release / SEQ
    lines = _lines(path)
    parts = lines[6].split(",")
    parts[20] = bad
    lines[6] = ",".join(parts)
    _write(path, lines)
    _expect(mini_release, "value 21 is not finite", line=7)


def test_empty_file(mini_release: Path) -> None:
    (mini_release / SEQ).write_text("")
    _expect(mini_release, "file is empty")


def test_truncated_last_line(mini_release: Path) -> None:
    path = mini_release / SEQ
    lines = _lines(path)
    lines[-1] = lines[-1][: len(lines[-1]) // 2]
    _write(path, lines, end="")
    _expect(mini_release, "truncated last line", line=len(lines))


def test_last_line_without_newline_but_complete_is_fine(mini_release: Path) -> None:
    path = mini_release / SEQ
    lines = _lines(path)
    _write(path, lines, end="")
    caps = sbu.read_group(mini_release / "s01s02")
    assert caps[0].n_frames == len(lines)


def test_frame_gap_is_repaired_and_logged(mini_release: Path, caplog) -> None:
    path = mini_release / SEQ
    lines = _lines(path)
    del lines[10:13]  # three frames missing
    _write(path, lines)
    with caplog.at_level(logging.WARNING):
        caps = sbu.read_group(mini_release / "s01s02")
    cap = caps[0]
    assert cap.n_frames == len(lines)
    assert len(cap.repairs) == 1 and "3 missing" in cap.repairs[0]
    assert "repaired" in caplog.text and str(path) in caplog.text
    # timing keeps the gap: 3 frames of 1/15 s missing between frames 10 and 11 (0-based)
    dt = np.diff(cap.time_s)
    assert dt[9] == pytest.approx(4 / 15, abs=1e-6)
    assert np.allclose(np.delete(dt, 9), 1 / 15, atol=1e-6)


def test_exact_duplicate_line_is_dropped(mini_release: Path) -> None:
    path = mini_release / SEQ
    lines = _lines(path)
    lines.insert(5, lines[4])
    _write(path, lines)
    cap = sbu.read_group(mini_release / "s01s02")[0]
    assert cap.n_frames == len(lines) - 1
    assert len(cap.repairs) == 1 and "duplicate" in cap.repairs[0]


def test_repeated_frame_number_with_other_values(mini_release: Path) -> None:
    path = mini_release / SEQ
    lines = _lines(path)
    first = lines[4].split(",")[0]
    parts = lines[5].split(",")
    parts[0] = first
    lines[5] = ",".join(parts)
    _write(path, lines)
    _expect(mini_release, f"frame number {first} repeats with different values", line=6)


def test_frame_number_going_back(mini_release: Path) -> None:
    path = mini_release / SEQ
    lines = _lines(path)
    lines[3], lines[4] = lines[4], lines[3]
    _write(path, lines)
    _expect(mini_release, "goes back", line=5)


def test_sequence_folder_without_file(mini_release: Path) -> None:
    (mini_release / SEQ).unlink()
    err = _expect(mini_release, "sequence folder has no skeleton_pos.txt")
    assert err.path.endswith("s01s02/01/001")


def test_unknown_class_folder(mini_release: Path) -> None:
    (mini_release / "s01s02" / "09" / "001").mkdir(parents=True)
    err = _expect(mini_release, "unknown class folder '09'")
    assert err.path.endswith("s01s02/09")


def test_unreadable_file(mini_release: Path) -> None:
    path = mini_release / SEQ
    path.unlink()
    path.mkdir()  # a folder where the file should be: read fails even for root
    _expect(mini_release, "cannot read file")


def test_binary_file(mini_release: Path) -> None:
    (mini_release / SEQ).write_bytes(b"\x00\xff\xfe garbage")
    _expect(mini_release, "not a text file")


def test_other_entries_of_the_release_are_skipped_with_one_line_each(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    import json
    import subprocess
    import sys

    from tests.reliability.cases_sbu import build

    root = build(tmp_path)
    (root / "S05S03" / "01").mkdir(parents=True)
    (root / "s05s02_copy").mkdir()
    (root / "notes.txt").write_text("x")
    (root / ".hidden").mkdir()
    with caplog.at_level(logging.DEBUG):
        assert sbu.groups(root) == ["s01s02"]
        assert sbu.groups(root) == ["s01s02"]  # a second listing warns no more
    skipped = [r.getMessage() for r in caplog.records
               if "skipped" in r.getMessage() and r.levelno == logging.WARNING]
    assert len(skipped) == 2
    assert skipped[0].startswith(f"{root / 'S05S03'}: skipped (not a set folder")
    assert skipped[1].startswith(f"{root / 's05s02_copy'}: skipped (not a set folder")
    # a regular file (the release's README.md) is not worth a warning: a debug line
    debug = [r.getMessage() for r in caplog.records
             if "skipped" in r.getMessage() and r.levelno == logging.DEBUG]
    assert debug[0].startswith(f"{root / 'notes.txt'}: skipped (a file")
    # ... and in the log of `srbp index` (the index job of the workflow)
    spec = json.dumps({"root": str(root)})
    frames = tmp_path / "frames" / "s01s02.parquet"

    def srbp(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "srbp.cli", *args], capture_output=True,
                              text=True, check=True)

    srbp("ingest", "--dataset", "sbu", "--spec", spec, "--group", "s01s02", "--out", str(frames))
    res = srbp("index", "--dataset", "sbu", "--spec", spec, "--frames", str(frames), "--out",
               str(tmp_path / "index.parquet"))
    lines = [ln for ln in res.stderr.splitlines() if ": skipped (" in ln]
    assert len(lines) == 2 and all("WARNING" in ln for ln in lines)
