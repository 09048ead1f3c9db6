"""Kind ``table`` with the skeleton settings, through ``srbp ingest``: the real CMU takes as
tables (BVH -> table -> ingest gives the BVH reader's frames), ``map_to`` from another
skeleton (cmu31_mb) onto kinect15, and resampling's ``max_gap_s`` on a real SBU file with a
gap in its frame numbers."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from srbp.cli import main
from srbp.datasets import sbu
from srbp.frames import read_captures
from srbp.topology import load as load_topology
from tests.cmu_tables import MB_TAKES, bvh_options, table_options, write_take_tables
from tests.datasets.test_table import SBU_AS_TABLE

#: float32 metres written as float64 centimetres and read back: at most one float32 ulp at
#: 2 m (2.4e-7 m); the tolerance the round trip is held to
TOLERANCE_M = 1e-6


def _ingest(name: str, spec: dict, group: str, out: Path) -> list:
    assert main(["ingest", "--dataset", name, "--spec", json.dumps(spec), "--group", group,
                 "--out", str(out)]) == 0
    return list(read_captures(out))


@pytest.fixture(scope="module")
def cmu_tables(cmu_root: Path, tmp_path_factory) -> tuple[Path, dict]:
    root = tmp_path_factory.mktemp("cmu_tables")
    return root, write_take_tables(cmu_root, root)


@pytest.mark.parametrize("group", sorted(MB_TAKES))
def test_bvh_to_table_to_ingest_gives_the_bvh_frames(cmu_root, cmu_tables, tmp_path, group):
    """Round trip through kind `table` on the files' own skeleton at 120 fps: positions equal
    the BVH reader's to 1e-6 m, frame for frame, same times and people."""
    root, written = cmu_tables
    (tab,) = _ingest("cmu_table", table_options(root), group, tmp_path / "t.parquet")
    (ref,) = _ingest("cmu", bvh_options(cmu_root), group, tmp_path / "b.parquet")
    assert tab.positions.shape == ref.positions.shape == written[group].shape
    assert tab.positions.shape[2] == len(load_topology("cmu31_mb").joints)
    np.testing.assert_allclose(tab.positions, written[group], rtol=0, atol=TOLERANCE_M)
    np.testing.assert_allclose(tab.positions, ref.positions, rtol=0, atol=TOLERANCE_M)
    np.testing.assert_array_equal(tab.time_s, ref.time_s)
    assert tab.fps == ref.fps == 120
    assert tab.persons == ref.persons == ("A", "B")
    label = MB_TAKES[group][0]
    assert tab.sequence_id == f"cmu_table/{group}/{label}/{label}"


@pytest.mark.parametrize("group", sorted(MB_TAKES))
def test_map_to_on_kind_table_equals_the_bvh_kinds(cmu_root, cmu_tables, tmp_path, group):
    """A table of another skeleton (CMU's 31 joints) mapped onto kinect15 and resampled to
    15 fps gives the frames kind `bvh` gives with the same map_to and fps_out."""
    root, _ = cmu_tables
    mapped = {"map_to": "kinect15", "fps_out": 15}
    (tab,) = _ingest("cmu_table", table_options(root, **mapped), group, tmp_path / "t.parquet")
    (ref,) = _ingest("cmu", bvh_options(cmu_root, **mapped), group, tmp_path / "b.parquet")
    from srbp.io.parquet import read_metadata

    meta = read_metadata(tmp_path / "t.parquet")
    assert meta["topology"]["name"] == "kinect15" and meta["fps"] == [15.0]
    assert tab.positions.shape == ref.positions.shape
    assert tab.positions.shape[1:] == (2, 15, 3)
    np.testing.assert_allclose(tab.positions, ref.positions, rtol=0, atol=TOLERANCE_M)
    np.testing.assert_array_equal(tab.source_frames, ref.source_frames)


def test_map_to_on_kind_table_names_a_joint_the_map_needs(cmu_tables, tmp_path, capsys):
    root, _ = cmu_tables
    copy = tmp_path / "tables"
    shutil.copytree(root, copy)
    path = copy / "s20s21" / "high_five" / "high_five-B.csv"
    lines = path.read_text().splitlines()
    k = lines[0].split(",").index("RightHand_y")
    path.write_text("\n".join(",".join(c for i, c in enumerate(ln.split(",")) if i != k)
                              for ln in lines) + "\n")
    out = tmp_path / "out" / "s20s21.parquet"
    spec = table_options(copy, map_to="kinect15", fps_out=15)
    assert main(["ingest", "--dataset", "cmu_table", "--spec", json.dumps(spec),
                 "--group", "s20s21", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == (f"srbp ingest: error: {path}: missing column 'RightHand_y' (joint "
                       "'RightHand', axis y, person 'B')")
    assert not out.exists()
    # a joint the map does not read may be absent: LThumb is not in cmu31_mb-to-kinect15
    k = lines[0].split(",").index("LThumb_x")
    path.write_text("\n".join(",".join(c for i, c in enumerate(ln.split(",")) if i != k)
                              for ln in lines) + "\n")
    (cap,) = _ingest("cmu_table", spec, "s20s21", out)
    assert np.isfinite(cap.positions).all()


# ------------------------------------------------------------------ max_gap_s
@pytest.fixture
def sbu_with_gap(sbu_root: Path, tmp_path: Path) -> tuple[Path, np.ndarray, np.ndarray]:
    """A copy of one real SBU sequence without its 6th-8th lines (a gap of 3 frames), and the
    original's frame numbers and positions."""
    src = sbu_root / "s01s02" / "01" / "001" / sbu.FILE_NAME
    frames, pos, _, _ = sbu.read_file(src)
    assert np.array_equal(np.diff(frames), np.ones(len(frames) - 1))  # no gap of its own
    dst = tmp_path / "sbu" / "s01s02" / "01" / "001" / sbu.FILE_NAME
    dst.parent.mkdir(parents=True)
    lines = src.read_text().splitlines(keepends=True)
    dst.write_text("".join(lines[:5] + lines[8:]))
    return dst.parents[2].parent, frames, pos


def _sbu_table(root: Path, **changes) -> dict:
    spec = {"kind": "table", **SBU_AS_TABLE, "root": str(root), **changes}
    spec.pop("folds")
    return spec


def test_max_gap_s_through_ingest(sbu_with_gap, tmp_path):
    """fps_out 15 over a file with three frames missing (its 5th and 9th frames are 4/15 s =
    0.27 s apart): max_gap_s 0.2 leaves the three output frames of the gap NaN, 0.3 bridges
    them linearly, as does no max_gap_s; every other frame is the file's own."""
    root, frames, pos = sbu_with_gap
    short = _ingest("t", _sbu_table(root, fps_out=15, max_gap_s=0.2), "s01s02",
                    tmp_path / "a.parquet")[0]
    from srbp.io.parquet import read_metadata

    (seq,) = read_metadata(tmp_path / "a.parquet")["sequences"]  # the gap is a repair
    assert seq["repairs"] == [f"line 6: frame numbers skip from {frames[4]} to {frames[8]} (3 "
                              "missing); kept with recorded times"]
    wide = _ingest("t", _sbu_table(root, fps_out=15, max_gap_s=0.3), "s01s02",
                   tmp_path / "b.parquet")[0]
    free = _ingest("t", _sbu_table(root, fps_out=15), "s01s02", tmp_path / "c.parquet")[0]
    assert short.n_frames == wide.n_frames == free.n_frames == len(frames)
    gap = [5, 6, 7]
    kept = [k for k in range(len(frames)) if k not in gap]
    assert np.isnan(short.positions[gap]).all()
    assert np.isfinite(short.positions[kept]).all()
    np.testing.assert_array_equal(short.positions[kept], pos[kept])
    np.testing.assert_array_equal(wide.positions, free.positions)
    np.testing.assert_array_equal(wide.positions[kept], pos[kept])
    w = (np.array(gap) - 4) / 4.0  # times between the file's frames 5 and 9 (0-based 4, 8)
    line = pos[4][None] + w[:, None, None, None] * (pos[8] - pos[4])[None]
    np.testing.assert_allclose(wide.positions[gap], line, rtol=0, atol=1e-6)


@pytest.mark.parametrize(("changes", "message"), [
    ({"max_gap_s": 0.2}, r"dataset 't': max_gap_s applies to resampling; set fps_out too"),
    ({"fps_out": 15, "max_gap_s": -0.1}, r"datasets\.t\.max_gap_s: -0\.1 is less than the "
                                         r"minimum of 0"),
])
def test_max_gap_s_config_errors(sbu_with_gap, tmp_path, capsys, changes, message):
    import re

    root, _, _ = sbu_with_gap
    out = tmp_path / "out.parquet"
    assert main(["ingest", "--dataset", "t", "--spec", json.dumps(_sbu_table(root, **changes)),
                 "--group", "s01s02", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert re.search(message, err[-1]), err
    assert not out.exists()
