"""Table datasets beyond plain frame numbers, through ``srbp ingest`` / ``srbp index``: a time
column of steps (``time_values: steps``), jittery times resampled onto the frame grid,
``handedness: left``, a manifest's extra columns kept as per-sequence metadata in the index,
and a manifest segment's ``stop`` excluded."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from srbp.cli import main
from srbp.datasets import manifest as manifest_mod
from srbp.datasets.table import times as tt
from srbp.frames import read_captures
from srbp.io.parquet import read_metadata
from srbp.topology import load as load_topology

JOINTS = load_topology("kinect15").joints
TRUE_FPS = 29.97


def _motion(times: np.ndarray, seed: int = 0) -> np.ndarray:
    """(T, 1, J, 3) metres moving linearly in time (so interpolation on the real times is
    exact): p(t) = a + v t."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(-1, 1, size=(1, len(JOINTS), 3))
    v = rng.uniform(-0.5, 0.5, size=(1, len(JOINTS), 3))
    return a[None] + v[None] * times[:, None, None, None]


def _write_wide(path: Path, stamps: list[str], pos: np.ndarray) -> None:
    """One person's wide CSV: a ``t`` column (the given cells), then ``<joint>_<axis>``."""
    head = ["t"] + [f"{j}_{a}" for j in JOINTS for a in "xyz"]
    rows = [",".join(head)] + [",".join([s, *map(repr, pos[k, 0].reshape(-1).tolist())])
                               for k, s in enumerate(stamps)]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(rows) + "\n")


def _spec(root: Path, **changes) -> dict:
    return {"kind": "table", "root": str(root), "files": "{group}/{label}/{sequence}.csv",
            "coordinates": "{joint}_{axis}", "columns": {"time": "t"}, **changes}


def _ingest(spec: dict, out: Path, group: str = "g1", code: int = 0) -> list:
    assert main(["ingest", "--dataset", "mine", "--spec", json.dumps(spec), "--group", group,
                 "--out", str(out)]) == code
    return list(read_captures(out)) if code == 0 else []


def _jittery_times(n: int = 91) -> np.ndarray:
    """Times of a 29.97 fps recording whose steps jitter (four short steps of 0.032 s, then
    one of 0.0387 s, scaled to a mean of 1 / 29.97 s): 1 / the median step is 31.2 fps."""
    steps = np.resize([0.032, 0.032, 0.032, 0.032, 0.03868], n - 1)
    steps = steps * ((n - 1) / TRUE_FPS / steps.sum())
    return np.concatenate([[0.0], np.cumsum(steps)])


# ------------------------------------------------------------------ jittery times
def test_jittery_times_are_resampled_on_their_real_times(tmp_path):
    """No fps: the rate is 1 / the mean step (29.97, where 1 / the median step is not); the
    frames are the motion at k / 29.97 s, interpolated on the real times, within float32."""
    t = _jittery_times()
    pos = _motion(t)
    _write_wide(tmp_path / "g1" / "wave" / "s.csv", [repr(float(x)) for x in t], pos)
    assert abs(1 / np.median(np.diff(t)) - TRUE_FPS) > 0.1  # the median would be wrong
    (cap,) = _ingest(_spec(tmp_path), tmp_path / "f.parquet")
    assert cap.fps == pytest.approx(TRUE_FPS, rel=1e-9)
    assert cap.n_frames == len(t)
    np.testing.assert_array_equal(cap.source_frames, np.arange(len(t)))
    want = _motion(np.arange(len(t)) / cap.fps)
    np.testing.assert_allclose(cap.positions, want, rtol=0, atol=2e-6)
    (seq,) = read_metadata(tmp_path / "f.parquet")["sequences"]
    assert seq["repairs"][0].startswith(f"irregular times: {len(t)} rows resampled to "
                                        f"{len(t)} frames at 29.97 fps")


def test_jittery_times_at_the_datasets_fps_with_a_gap_and_two_rows_in_one_frame(tmp_path):
    """fps: 30 over 30 fps times with jitter, two rows 10 ms apart (no error) and 0.3 s
    missing: the frames of the gap are left out (their numbers skipped, noted); every other
    frame is the motion at its grid time."""
    rng = np.random.default_rng(4)
    t = np.arange(60) / 30 + rng.uniform(-0.006, 0.006, size=60)
    t[0] = 0.0
    t = np.sort(np.concatenate([t[:20], [t[19] + 0.01], t[29:]]))  # rows 20..28 missing
    pos = _motion(t, seed=2)
    _write_wide(tmp_path / "g1" / "wave" / "s.csv", [f"{x:.6f}" for x in t], pos)
    (cap,) = _ingest(_spec(tmp_path, fps=30), tmp_path / "f.parquet")
    assert cap.fps == 30
    frames = cap.source_frames
    assert frames[0] == 0 and not set(range(21, 28)) & set(frames.tolist())
    assert np.all(np.diff(frames) >= 1)
    np.testing.assert_allclose(cap.positions, _motion(frames / 30, seed=2), rtol=0, atol=2e-5)
    (seq,) = read_metadata(tmp_path / "f.parquet")["sequences"]
    assert any(r.startswith("no frame between frames") for r in seq["repairs"])


def test_regular_times_give_the_rows_as_read():
    """Times on the grid (written to the microsecond, one row missing): every row is a frame,
    numbered as its time says; no interpolation."""
    t = np.round(np.array([0, 1, 2, 4, 5, 6]) / 30, 6)
    grid = tt.frame_grid(t, 30.0)
    assert grid.exact and grid.repairs == []
    np.testing.assert_array_equal(grid.numbers, [0, 1, 2, 4, 5, 6])
    np.testing.assert_array_equal(grid.left, np.arange(6))


def test_frame_grid_units():
    t = np.array([0.0, 0.03, 0.055, 0.1, 0.4, 0.433])
    g = tt.frame_grid(t, 30.0)
    assert not g.exact
    # grid 0..12 (0.433 s = 12.99 frames); 0.1 s is frame 3; the 0.3 s between 0.1 s and
    # 0.4 s (9 frames) is a gap: frames 4..11 left out
    np.testing.assert_array_equal(g.numbers, [0, 1, 2, 3, 12])
    values = np.arange(6, dtype=np.float64)[:, None] * 10.0
    out = g.apply(values)
    assert out[0, 0] == 0.0 and out[3, 0] == pytest.approx(30.0)
    # frame 1 (0.0333 s) lies between rows 1 (0.03 s) and 2 (0.055 s), frame 2 (0.0667 s)
    # between rows 2 and 3 (0.1 s), frame 12 (0.4 s) between rows 4 and 5
    assert out[1, 0] == pytest.approx(10 + 10 * (1 / 30 - 0.03) / (0.055 - 0.03))
    assert out[2, 0] == pytest.approx(20 + 10 * (2 / 30 - 0.055) / (0.1 - 0.055))
    assert out[4, 0] == pytest.approx(40.0)
    assert any("no frame between frames 3 and 12" in r for r in g.repairs)


@pytest.mark.parametrize(("stamps", "line", "message"), [
    (["0", "0.033", "0.033", "0.1"], 4, r"time 0\.033 s does not increase"),
    (["0", "0.05", "0.04", "0.1"], 4, r"time 0\.04 s does not increase"),
])
def test_non_increasing_times_stay_errors_naming_the_line(tmp_path, capsys, stamps, line,
                                                          message):
    _write_wide(tmp_path / "g1" / "wave" / "s.csv", stamps, _motion(np.zeros(4)))
    capsys.readouterr()
    _ingest(_spec(tmp_path), tmp_path / "f.parquet", code=2)
    err = capsys.readouterr().err
    assert f"s.csv:{line}: " in err and re.search(message, err), err


# ------------------------------------------------------------------ time steps
def test_a_column_of_steps_reads_as_the_absolute_times(tmp_path):
    t = _jittery_times(41)
    pos = _motion(t, seed=3)
    _write_wide(tmp_path / "a" / "g1" / "wave" / "s.csv", [repr(float(x)) for x in t], pos)
    steps = np.concatenate([[0.0], np.diff(t)])
    _write_wide(tmp_path / "b" / "g1" / "wave" / "s.csv", [repr(float(x)) for x in steps], pos)
    (a,) = _ingest(_spec(tmp_path / "a"), tmp_path / "a.parquet")
    (b,) = _ingest(_spec(tmp_path / "b", time_values="steps"), tmp_path / "b.parquet")
    assert a.fps == pytest.approx(b.fps, rel=1e-12) and a.n_frames == b.n_frames
    np.testing.assert_allclose(b.positions, a.positions, rtol=0, atol=1e-6)
    # regular steps: the rows as read
    _write_wide(tmp_path / "c" / "g1" / "wave" / "s.csv", ["0"] + ["0.04"] * 5,
                _motion(np.arange(6) * 0.04))
    (c,) = _ingest(_spec(tmp_path / "c", time_values="steps"), tmp_path / "c.parquet")
    assert c.fps == 25 and read_metadata(tmp_path / "c.parquet")["sequences"][0]["repairs"] == []
    np.testing.assert_array_equal(c.positions, _motion(np.arange(6) * 0.04).astype(np.float32))


def test_a_step_that_is_not_positive_names_its_line(tmp_path, capsys):
    _write_wide(tmp_path / "g1" / "wave" / "s.csv", ["0", "0.04", "0", "0.04"],
                _motion(np.zeros(4)))
    capsys.readouterr()
    _ingest(_spec(tmp_path, time_values="steps"), tmp_path / "f.parquet", code=2)
    assert "s.csv:4: time step 0 s is not positive (time_values: steps)" in \
        capsys.readouterr().err


def test_steps_need_a_wide_table_with_a_time_column(tmp_path, capsys):
    from srbp.datasets.table import TableSettings
    from srbp.errors import ConfigError

    with pytest.raises(ConfigError, match=r"datasets\.m\.time_values: steps needs a time col"):
        TableSettings.from_options("m", {**_spec(tmp_path), "layout": "long",
                                         "time_values": "steps"})
    with pytest.raises(ConfigError, match=r"time_values: 'dt' is not absolute or steps"):
        TableSettings.from_options("m", {**_spec(tmp_path), "time_values": "dt"})


# ------------------------------------------------------------------ handedness
@pytest.mark.parametrize(("up", "axis"), [("+y", 2), ("+z", 1)])
def test_left_handed_coordinates(tmp_path, up, axis):
    """handedness: left mirrors the source's last horizontal axis (z; y with Z up): the
    mirrored file reads as the right-handed one."""
    t = np.arange(5) / 30
    pos = _motion(t, seed=6)
    _write_wide(tmp_path / "r" / "g1" / "wave" / "s.csv", [repr(float(x)) for x in t], pos)
    mirrored = pos.copy()
    mirrored[..., axis] *= -1
    _write_wide(tmp_path / "l" / "g1" / "wave" / "s.csv", [repr(float(x)) for x in t], mirrored)
    (r,) = _ingest(_spec(tmp_path / "r", up=up), tmp_path / "r.parquet")
    (lh,) = _ingest(_spec(tmp_path / "l", up=up, handedness="left"), tmp_path / "l.parquet")
    np.testing.assert_array_equal(lh.positions, r.positions)


# ------------------------------------------------------------------ manifest
def _manifest_dataset(tmp_path: Path, header: str, rows: list[str]) -> dict:
    t = np.arange(8) / 30
    _write_wide(tmp_path / "rec" / "a.csv", [repr(float(x)) for x in t], _motion(t, seed=7))
    (tmp_path / "m.csv").write_text("\n".join([header, *rows]) + "\n")
    return {"kind": "table", "manifest": str(tmp_path / "m.csv"),
            "coordinates": "{joint}_{axis}", "columns": {"time": "t"}}


def test_manifest_extra_columns_are_sequence_metadata_in_the_index(tmp_path):
    spec = _manifest_dataset(tmp_path, "sequence,group,label,file,leader,notes",
                             ["s1,g1,wave,rec/a.csv,A,first take",
                              "s2,g1,hug,rec/a.csv,B,"])
    _ingest(spec, tmp_path / "g1.parquet")
    seqs = read_metadata(tmp_path / "g1.parquet")["sequences"]
    assert [s["metadata"] for s in seqs] == [{"leader": "A", "notes": "first take"},
                                            {"leader": "B", "notes": ""}]
    index = tmp_path / "index.parquet"
    assert main(["index", "--dataset", "mine", "--spec", json.dumps(spec), "--frames",
                 str(tmp_path / "g1.parquet"), "--out", str(index)]) == 0
    table = pq.read_table(index)
    assert table.column_names[-2:] == ["leader", "notes"]
    assert table.column("leader").to_pylist() == ["A", "B"]
    assert read_metadata(index)["sequence_metadata"] == ["leader", "notes"]
    assert table.schema.field("leader").metadata[b"description"] == (
        b"per-sequence metadata: the manifest's column 'leader' (text)")
    # the report's predictions carry them; the roles analysis compares them with the actor
    import pandas as pd

    from benchmarks.people_roles import recorded_roles_section
    from srbp.report.build import with_sequence_metadata

    pred = pd.DataFrame({"sequence_id": ["mine/g1/s2", "mine/g1/s1"], "fold": [1, 1]})
    joined = with_sequence_metadata(pred, [str(index)])
    assert joined["leader"].tolist() == ["B", "A"] and joined["fold"].tolist() == [1, 1]
    assert with_sequence_metadata(pred, []) is pred
    act = pd.DataFrame({"sequence_id": ["mine/g1/s1", "mine/g1/s2"], "label": ["wave", "hug"],
                        "actor": ["A", "A"]})
    lines, counts = recorded_roles_section(act, table.to_pandas(), "leader")
    assert lines[-2:] == ["| wave | 1 | 1 |", "| hug | 1 | 0 |"]
    assert counts == {"wave": {"with_role": 1, "role_is_actor": 1},
                      "hug": {"with_role": 1, "role_is_actor": 0}}


def test_a_manifest_column_like_a_known_one_is_a_typo(tmp_path):
    from srbp.errors import CaptureError

    _manifest_dataset(tmp_path, "sequence,group,lable,file", ["s1,g1,wave,rec/a.csv"])
    with pytest.raises(CaptureError, match=r"m\.csv:1: unknown column 'lable' \(did you mean "
                                           r"'label'\?"):
        manifest_mod.load(tmp_path / "m.csv")


def test_a_manifest_stop_is_excluded(tmp_path):
    """start 2, stop 5: frames 2, 3 and 4 (Python slices); stop 8 (the recording's length)
    is its end."""
    spec = _manifest_dataset(tmp_path, "sequence,group,label,file,start,stop",
                             ["mid,g1,wave,rec/a.csv,2,5", "end,g1,hug,rec/a.csv,6,8"])
    end, mid = _ingest(spec, tmp_path / "g1.parquet")
    np.testing.assert_array_equal(mid.source_frames, [2, 3, 4])
    np.testing.assert_array_equal(end.source_frames, [6, 7])
    want = _motion(np.arange(8) / 30, seed=7).astype(np.float32)
    np.testing.assert_array_equal(mid.positions, want[2:5])
