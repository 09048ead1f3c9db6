"""The table reader (kind ``table``): layouts, formats, path patterns, units, up axes, manifest,
and the SBU release read as a table giving the ``sbu`` reader's frames exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml

from srbp.datasets import sbu
from srbp.datasets import table as tb
from srbp.errors import CaptureError
from srbp.frames import captures_to_table
from srbp.topology import load as load_topology

TOPO = load_topology("kinect15")
JOINTS = TOPO.joints

REPO = Path(__file__).resolve().parents[2]


#: the manual's page that shows the `sbu_as_table` config
TABLES_PAGE = REPO / "docs" / "datasets" / "tables.md"


def readme_sbu_as_table() -> dict:
    """The `sbu_as_table` config shown in the manual (docs/datasets/tables.md), as a dict."""
    text = TABLES_PAGE.read_text()
    block = text[text.index("  sbu_as_table:\n"):]
    block = block[: block.index("```")]
    entry = yaml.safe_load("datasets:\n" + block)["datasets"]["sbu_as_table"]
    assert entry.pop("kind") == "table"
    entry.pop("root")
    return entry


#: The SBU release as a `table` dataset (the manual's config).
SBU_AS_TABLE = readme_sbu_as_table()


def _cfg(name: str = "mine", **options) -> tb.TableSettings:
    return tb.TableSettings.from_options(name, options)


def _positions(T: int, P: int, seed: int = 0) -> np.ndarray:
    """(T, P, J, 3) positions in metres, values exactly representable in short decimals."""
    rng = np.random.default_rng(seed)
    return np.round(rng.uniform(-2, 2, size=(T, P, len(JOINTS), 3)), 3)


def _write_long(path: Path, pos: np.ndarray, persons, factor: float = 1.0,
                frames=None, sep: str = ",", time: bool = False) -> None:
    T, P, J, _ = pos.shape
    head = ["time" if time else "frame", "person", "joint", "x", "y", "z"]
    lines = [sep.join(head)]
    for t in range(T):
        f = frames[t] if frames is not None else t
        for p in range(P):
            for j in range(J):
                x, y, z = (pos[t, p, j] * factor).tolist()
                stamp = f"{f / 30:.6f}" if time else str(f)
                lines.append(sep.join([stamp, persons[p], JOINTS[j], repr(x), repr(y),
                                       repr(z)]))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")


# ------------------------------------------------------------------ real data: SBU as a table
def test_sbu_as_table_gives_the_sbu_readers_frames_exactly(sbu_root):
    options = dict(SBU_AS_TABLE)
    assert options.pop("folds") == sbu.fold_map()
    cfg = _cfg("sbu", root=str(sbu_root), **options)
    groups = tb.groups(cfg)
    assert groups == sbu.groups(sbu_root) and len(groups) == 21
    n = 0
    for g in groups:
        ours = tb.read_group(cfg, g, JOINTS)
        theirs = sbu.read_group(sbu_root / g, dataset="sbu")
        assert captures_to_table(ours, TOPO).equals(captures_to_table(theirs, TOPO)), g
        for a, b in zip(ours, theirs, strict=True):
            assert (a.fps, a.checksum, a.repairs, a.source) == (b.fps, b.checksum, b.repairs,
                                                                b.source)
        n += len(ours)
        assert tb.group_files(cfg, g) == sbu.group_files(sbu_root / g)
    assert n == 282


# ------------------------------------------------------------------ layouts and formats
def test_long_csv_with_named_persons_cm_and_z_up(tmp_path):
    pos = _positions(5, 2)
    # source: centimetres, Z up (x, y, z)_src with y_src = -z_out, z_src = y_out
    src = np.stack([pos[..., 0], -pos[..., 2], pos[..., 1]], axis=-1)
    _write_long(tmp_path / "g1" / "wave" / "t1.csv", src, ["left", "right"], factor=100.0)
    cfg = _cfg(root=str(tmp_path), files="{group}/{label}/{sequence}.csv", layout="long",
               persons=["left", "right"], units="cm", up="+z", fps=30)
    (cap,) = tb.read_group(cfg, "g1", JOINTS)
    assert cap.sequence_id == "mine/g1/wave/t1" and cap.label == "wave"
    assert cap.persons == ("A", "B") and cap.fps == 30
    np.testing.assert_allclose(cap.positions, pos, atol=1e-6)
    np.testing.assert_array_equal(cap.source_frames, np.arange(5))


def test_long_rows_in_any_order_and_a_time_column(tmp_path):
    pos = _positions(4, 2)
    path = tmp_path / "g1" / "hug" / "s.csv"
    _write_long(path, pos, ["A", "B"], time=True, frames=[0, 1, 3, 4])
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], *reversed(lines[1:])]) + "\n")
    cfg = _cfg(root=str(tmp_path), files="{group}/{label}/{sequence}.csv", layout="long",
               columns={"time": "time"})
    (cap,) = tb.read_group(cfg, "g1", JOINTS)
    assert cap.fps == pytest.approx(30.0, rel=1e-4)
    np.testing.assert_array_equal(cap.source_frames, [0, 1, 3, 4])
    np.testing.assert_allclose(cap.time_s, [0, 1 / 30, 3 / 30, 4 / 30], atol=1e-6)
    np.testing.assert_allclose(cap.positions, pos, atol=1e-6)


def test_wide_template_one_tsv_file_per_person(tmp_path):
    pos = _positions(6, 2, seed=3)
    for p, name in enumerate(("p1", "p2")):
        head = ["frame", "quality"] + [f"{j}.{a}" for j in JOINTS for a in "XYZ"]
        rows = ["\t".join(head)]
        for t in range(6):
            rows.append("\t".join([str(t + 10), "0.9", *map(repr, pos[t, p].reshape(-1).tolist())]))
        f = tmp_path / "g2" / "push" / f"take3_{name}.tsv"
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text("\n".join(rows) + "\n")
    cfg = _cfg(root=str(tmp_path), files="{group}/{label}/{sequence}_{person}.tsv",
               coordinates="{joint}.{axis}", columns={"frame": "frame"}, fps=25)
    assert tb.groups(cfg) == ["g2"]
    (cap,) = tb.read_group(cfg, "g2", JOINTS)
    assert cap.sequence_id == "mine/g2/push/take3" and cap.participants == ("p1", "p2")
    np.testing.assert_array_equal(cap.positions, pos.astype(np.float32))
    np.testing.assert_array_equal(cap.source_frames, np.arange(10, 16))
    assert len(tb.group_files(cfg, "g2")) == 2


def test_wide_whitespace_positional_with_per_axis_scale_and_offset(tmp_path):
    pos = _positions(3, 1, seed=4)
    raw = (pos * 1000.0 - np.array([0.0, 50.0, 0.0])) / np.array([1.0, 2.0, -1.0])  # mm
    lines = ["  ".join(["7", *map(repr, raw[t, 0].reshape(-1).tolist())]) for t in range(3)]
    f = tmp_path / "solo" / "g1.txt"
    f.parent.mkdir(parents=True)
    f.write_text("\n".join(lines) + "\n")
    cfg = _cfg(root=str(tmp_path), files="{sequence}/{group}.txt", format="whitespace",
               header=False, leading=1, persons=1, joints=list(JOINTS), labelled=False,
               scale=[1, 2, -1], offset=[0, 50, 0], units=0.001, fps=10)
    (cap,) = tb.read_group(cfg, "g1", JOINTS)
    assert cap.label == "" and cap.n_persons == 1
    np.testing.assert_allclose(cap.positions, pos, atol=1e-6)


@pytest.mark.parametrize("layout", ["long", "wide"])
def test_parquet_files(tmp_path, layout):
    pos = _positions(4, 3, seed=5)
    T, P, J, _ = pos.shape
    if layout == "long":
        t, p, j = np.meshgrid(np.arange(T), np.arange(P), np.arange(J), indexing="ij")
        table = pa.table({
            "frame": t.reshape(-1), "person": pa.array([f"h{k}" for k in p.reshape(-1)]),
            "joint": pa.array([JOINTS[k] for k in j.reshape(-1)]).dictionary_encode(),
            "x": pos[..., 0].reshape(-1), "y": pos[..., 1].reshape(-1),
            "z": pos[..., 2].reshape(-1)})
        opts = {"layout": "long"}
    else:
        cols = {"frame": np.arange(T)}
        for p in range(P):
            for j, name in enumerate(JOINTS):
                for a, axis in enumerate("xyz"):
                    cols[f"h{p}/{name}/{axis}"] = pos[:, p, j, a]
        table = pa.table(cols)
        opts = {"coordinates": "{person}/{joint}/{axis}", "columns": {"frame": "frame"}}
    f = tmp_path / "g1" / "trio" / "s1.parquet"
    f.parent.mkdir(parents=True)
    pq.write_table(table, f)
    cfg = _cfg(root=str(tmp_path), files="{group}/{label}/{sequence}.parquet", fps=15, **opts)
    (cap,) = tb.read_group(cfg, "g1", JOINTS)
    assert cap.n_persons == 3
    np.testing.assert_array_equal(cap.positions, pos.astype(np.float32))


def test_up_axes_are_proper_rotations():
    cfg = _cfg(root="/", files="{group}/{label}.csv", fps=1, joints=["a"])
    v = np.array([[1.0, 2.0, 3.0], [-4.0, 0.5, 7.0]])
    for up, (src, sign) in {"+x": (0, 1), "-x": (0, -1), "+y": (1, 1), "-y": (1, -1),
                            "+z": (2, 1), "-z": (2, -1)}.items():
        c = tb.TableSettings(**{**cfg.__dict__, "up": up})
        out = tb.to_metres(v, c, (1.0, 1.0))
        np.testing.assert_array_equal(out[:, 1], sign * v[:, src])   # the up axis becomes +Y
        R = tb.to_metres(np.eye(3), c, (1.0, 1.0)).T                  # columns = images of e_i
        assert np.linalg.det(R) == pytest.approx(1.0)
        np.testing.assert_allclose(R @ R.T, np.eye(3))


def test_units_and_fractions():
    assert tb.unit_ratio("mm", "u") == (1.0, 1000.0)
    assert tb.unit_ratio("inch", "u") == (127.0, 5000.0)
    assert tb.unit_ratio(0.05644, "u") == (0.05644, 1.0)
    assert tb.settings._ratio("10000/7.8125", "s") == (10000.0, 7.8125)


# ------------------------------------------------------------------ manifest
def test_manifest_per_person_files_offsets_and_segments(tmp_path):
    pos = _positions(12, 2, seed=6)
    _write_long(tmp_path / "rec" / "a.csv", pos[:, :1], ["A"])
    # person B's recording started two frames earlier: its frame k + 2 is A's frame k
    early = np.concatenate([_positions(2, 1, seed=7), pos[:, 1:]], axis=0)
    _write_long(tmp_path / "rec" / "b.csv", early, ["B"])
    (tmp_path / "m.csv").write_text(
        "sequence,group,label,fold,file_A,file_B,offset_B,start,stop\n"
        "first,g1,wave,3,rec/a.csv,rec/b.csv,2,0,5\n"
        "second,g1,hug,,rec/a.csv,rec/b.csv,2,5,\n")
    cfg = _cfg(manifest=str(tmp_path / "m.csv"), layout="long", fps=30)
    assert tb.groups(cfg) == ["g1"]
    first, second = tb.read_group(cfg, "g1", JOINTS)
    assert (first.sequence_id, first.label, second.label) == ("mine/g1/first", "wave", "hug")
    np.testing.assert_array_equal(first.positions, pos[:5].astype(np.float32))
    np.testing.assert_array_equal(second.positions, pos[5:].astype(np.float32))
    np.testing.assert_array_equal(second.source_frames, np.arange(5, 12))
    assert tb.fold_map(cfg, {}) == {"g1": 3}


def test_folds_config_then_leave_one_group_out(tmp_path):
    for g in ("g1", "g2", "g3"):
        _write_long(tmp_path / g / "wave" / "s.csv", _positions(2, 2), ["A", "B"])
    cfg = _cfg(root=str(tmp_path), files="{group}/{label}/{sequence}.csv", layout="long",
               fps=30)
    assert tb.fold_map(cfg, {}) == {"g1": 1, "g2": 2, "g3": 3}
    assert tb.fold_map(cfg, {"g1": 1, "g2": 1, "g3": 2}) == {"g1": 1, "g2": 1, "g3": 2}


def test_joints_a_map_does_not_need_may_be_absent(tmp_path):
    pos = _positions(3, 1, seed=8)
    keep = [j for j in JOINTS if j != "neck"]
    head = ["frame"] + [f"{j}.{a}" for j in keep for a in "xyz"]
    path = tmp_path / "g" / "l" / "s.csv"
    path.parent.mkdir(parents=True)
    path.write_text("\n".join([",".join(head)] + [",".join(
        [str(t), *(repr(pos[t, 0, JOINTS.index(j), a].item()) for j in keep for a in range(3))])
        for t in range(3)]))
    cfg = _cfg(root=str(tmp_path), files="{group}/{label}/{sequence}.csv",
               coordinates="{joint}.{axis}", columns={"frame": "frame"}, fps=30)
    with pytest.raises(CaptureError, match=r"s.csv: missing column 'neck.x' \(joint 'neck'"):
        tb.read_group(cfg, "g", JOINTS)
    (cap,) = tb.read_group(cfg, "g", JOINTS, required=keep)
    k = JOINTS.index("neck")
    assert np.isnan(cap.positions[:, 0, k]).all()
    np.testing.assert_array_equal(np.delete(cap.positions, k, axis=2),
                                  np.delete(pos, k, axis=2).astype(np.float32))


# ------------------------------------------------------------------ the registered kind
def test_kind_table_is_registered_validated_and_skipped_when_absent(tmp_path, sbu_root):
    from srbp.datasets.registry import DatasetSpec
    from srbp.errors import ConfigError

    text = TABLES_PAGE.read_text()
    block = text[text.index("  sbu_as_table:\n"):]
    entry = yaml.safe_load("datasets:\n" + block[: block.index("```")])["datasets"][
        "sbu_as_table"]
    spec = DatasetSpec.from_dict("sbu", {**entry, "root": str(sbu_root)})
    assert spec.kind == "table" and spec.kind_impl.unavailable(spec) is None
    assert spec.groups() == sbu.groups(sbu_root)
    assert spec.group_inputs("s01s02") == sbu.group_files(sbu_root / "s01s02")
    assert spec.fold_map() == sbu.fold_map()
    ours = spec.read_group("s02s01")
    theirs = sbu.read_group(sbu_root / "s02s01", dataset="sbu")
    assert captures_to_table(ours, TOPO).equals(captures_to_table(theirs, TOPO))

    gone = DatasetSpec.from_dict("mine", {**entry, "root": str(tmp_path / "absent")})
    assert "does not exist" in gone.kind_impl.unavailable(gone)
    with pytest.raises(ConfigError, match=r"datasets.mine: unknown setting\(s\) colums"):
        DatasetSpec.from_dict("mine", {**entry, "colums": {}})
    with pytest.raises(ConfigError, match=r"datasets.mine.layout"):
        DatasetSpec.from_dict("mine", {**entry, "layout": "tall"})


def test_a_listed_persons_name_ends_the_sequence_field(tmp_path):
    """`{sequence}_{person}` with sequence names holding '_': the dataset's listed persons
    decide the split (high_five_A is high_five / A); an unlisted person is still an error."""
    pos = _positions(4, 1, seed=3)
    head = ["frame"] + [f"{j}_{a}" for j in JOINTS for a in "xyz"]
    for person in ("A", "B"):
        path = tmp_path / "g1" / "high_five" / f"high_five_{person}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("\n".join([",".join(head)] + [",".join(
            [str(t), *(repr(v) for v in pos[t, 0].reshape(-1).tolist())]) for t in range(4)]))
    cfg = _cfg(root=str(tmp_path), files="{group}/{label}/{sequence}_{person}.csv",
               persons=["A", "B"], coordinates="{joint}_{axis}", columns={"frame": "frame"},
               fps=30)
    (cap,) = tb.read_group(cfg, "g1", JOINTS)
    assert cap.sequence_id == "mine/g1/high_five/high_five" and cap.n_persons == 2
    np.testing.assert_array_equal(cap.positions[:, 0], pos[:, 0].astype(np.float32))
    (tmp_path / "g1" / "high_five" / "high_five_C.csv").write_text("frame\n0\n")
    with pytest.raises(CaptureError, match=r"high_five_C\.csv: unknown person 'five_C' in the "
                                           r"file name"):
        tb.read_group(cfg, "g1", JOINTS)


# ------------------------------------------------------------------ reliability (issue 20)
def test_manifest_file_outside_the_root_needs_the_setting(tmp_path):
    pos = _positions(4, 2)
    root, elsewhere = tmp_path / "data", tmp_path / "elsewhere"
    _write_long(root / "in.csv", pos, ["A", "B"])
    _write_long(elsewhere / "out.csv", pos, ["A", "B"])
    (tmp_path / "m.csv").write_text("sequence,group,label,file\n"
                                    "s1,g1,wave,in.csv\ns2,g2,wave,../elsewhere/out.csv\n")
    opts = {"root": str(root), "manifest": str(tmp_path / "m.csv"), "layout": "long",
            "fps": 30}
    cfg = _cfg(**opts)
    assert tb.groups(cfg) == ["g1", "g2"]
    (cap,) = tb.read_group(cfg, "g1", JOINTS)  # the other group still reads
    with pytest.raises(CaptureError, match=r"m\.csv:3: column 'file': file '\.\./elsewhere/"
                                           r"out\.csv' is outside the dataset root"):
        tb.read_group(cfg, "g2", JOINTS)
    (out,) = tb.read_group(_cfg(**opts, allow_outside_root=True), "g2", JOINTS)
    np.testing.assert_array_equal(out.positions, cap.positions)


def test_digit_separator_in_a_cell_is_not_a_number(tmp_path):
    pos = _positions(3, 2)
    path = tmp_path / "g1" / "wave" / "t1.csv"
    _write_long(path, pos, ["A", "B"])
    cfg = _cfg(root=str(tmp_path), files="{group}/{label}/{sequence}.csv", layout="long",
               fps=30)
    ref = tb.read_group(cfg, "g1", JOINTS)[0].positions
    lines = path.read_text().splitlines()
    parts = lines[3].split(",")
    parts[-1] = "1_0"  # float() reads it as 10
    path.write_text("\n".join([*lines[:3], ",".join(parts), *lines[4:]]) + "\n")
    with pytest.raises(CaptureError, match=r"t1\.csv:4: .* is not a number: '1_0'$"):
        tb.read_group(cfg, "g1", JOINTS)
    lines[3] = lines[3].replace(",", ",\u00a0")  # non-ASCII spaces around numbers: still read
    path.write_text("\n".join(lines) + "\n")
    np.testing.assert_array_equal(tb.read_group(cfg, "g1", JOINTS)[0].positions, ref)
