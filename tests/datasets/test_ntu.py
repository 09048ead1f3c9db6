"""Kind ``ntu``: the ``.skeleton`` format read exactly, the two people chosen by the documented
rule, takes quarantined in one line, and the published splits (the malformed files are cases
of the reliability corpus, ``tests/reliability/cases_ntu.py``).

Files are generated (``tests/datasets/ntu_files.py``) from real SBU sequences: read back on
kinect15 they must give the SBU frames they were made from, bit for bit.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from srbp.datasets import ntu
from srbp.datasets import sbu as sbu_reader
from srbp.datasets.registry import DatasetSpec
from srbp.errors import CaptureError, ConfigError
from tests.datasets import ntu_files as gen

SET = "s01s02"


def _name(setup: int, camera: int, performer: int, rep: int, action: int) -> str:
    return f"S{setup:03d}C{camera:03d}P{performer:03d}R{rep:03d}A{action:03d}"


@pytest.fixture(scope="module")
def sbu_set(sbu_root: Path):
    """The real captures of one SBU set."""
    return sbu_reader.read_group(sbu_root / SET)


def _from_sbu(root: Path, caps, setup: int = 1, performer: int = 1, camera: int = 1
              ) -> dict[str, object]:
    """One NTU file per SBU capture (class k -> action 49 + k, its n-th take -> replication
    n); returns sample name -> the capture."""
    out, seen = {}, {}
    for cap in caps:
        k = int(cap.sequence_id.split("/")[2])
        seen[k] = seen.get(k, 0) + 1
        name = _name(setup, camera, performer, seen[k], 49 + k)
        gen.write(root / f"{name}.skeleton",
                  gen.two_person_frames(gen.to_kinect25(cap.positions)))
        out[name] = cap
    return out


def _spec(root: Path, **options) -> DatasetSpec:
    return DatasetSpec.from_dict("ntu", {"kind": "ntu", "root": str(root), **options})


# --------------------------------------------------------------------------- the format
def test_a_hand_written_file_is_read_exactly(tmp_path: Path) -> None:
    a = np.arange(75, dtype=float).reshape(25, 3) / 100
    b = np.round(-a - 0.5, 2)
    path = gen.write(tmp_path / "S001C002P003R002A058.skeleton",
                     [[(11, a), (22, b)], [(22, b + 1)], []])
    sk = ntu.read_skeleton(path)
    assert sk.n_frames == 3
    assert sk.ids == [[11, 22], [22], []]
    # line 1: 3 frames; line 2: 2 bodies; line 3: body 11; line 4: 25; lines 5-29: joints
    assert sk.lines == [[3, 30], [58], []]  # frame 2: line 57 its body count
    np.testing.assert_array_equal(sk.xyz[0][0], a)
    np.testing.assert_array_equal(sk.xyz[0][1], b)
    np.testing.assert_array_equal(sk.xyz[1][0], np.vectorize(lambda v: float(f"{v:.9g}"))(b + 1))
    assert sk.xyz[0][0][24].tolist() == [0.72, 0.73, 0.74]
    assert sk.xyz[2].shape == (0, 25, 3)
    s = ntu.Sample.parse(path)
    assert (s.setup, s.camera, s.performer, s.replication, s.action) == (1, 2, 3, 2, 58)
    assert ntu.ACTIONS[s.action] == "handshaking"
    assert ntu.Sample.parse("S001C002P003R002A058x.skeleton") is None


def test_a_file_with_an_underscore_outside_the_joints_reads_the_same(tmp_path: Path) -> None:
    """The joint lines' fast path is skipped for a file holding ``_`` somewhere (here in a
    body line value the reader does not parse); the line-by-line path gives the same bits,
    and an ``_`` in a joint line is still an error naming its line."""
    a = np.arange(75, dtype=float).reshape(25, 3) / 7
    path = gen.write(tmp_path / "S001C001P001R001A050.skeleton", [[(11, a)], [(11, a + 1)]])
    plain = ntu.read_skeleton(path)
    lines = path.read_text().splitlines()
    tok = lines[2].split()
    lines[2] = " ".join([tok[0], "0_0", *tok[2:]])  # a body line value, not read
    path.write_text("\n".join(lines) + "\n")
    odd = ntu.read_skeleton(path)
    for f in range(2):
        np.testing.assert_array_equal(odd.xyz[f], plain.xyz[f])
    tok = lines[32].split()  # joint 1 of frame 2's body: line 33
    lines[32] = " ".join([*tok[:5], "1_5", *tok[6:]])
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(CaptureError, match=r"joint 1 line: value '1_5' is not a number") as e:
        ntu.read_skeleton(path)
    assert e.value.line == 33


def test_published_lists() -> None:
    """The class names and training subjects of the dataset's README and papers."""
    assert len(ntu.ACTIONS) == 120
    assert ntu.ACTION_NAMES[50] == "punching/slapping other person"
    assert ntu.ACTIONS[50] == "punching_slapping_other_person"
    assert ntu.ACTIONS[112] == "high_five"
    assert ntu.ACTION_NAMES[120] == "finger-guessing game (playing rock-paper-scissors)"
    assert len(set(ntu.ACTIONS.values())) == 120
    assert list(ntu.MUTUAL_60) == list(range(50, 61))
    assert list(ntu.MUTUAL_120) == [*range(50, 61), *range(106, 121)]
    assert list(ntu.CROSS_SUBJECT_TRAIN_60) == [
        1, 2, 4, 5, 8, 9, 13, 14, 15, 16, 17, 18, 19, 25, 27, 28, 31, 34, 35, 38]
    assert list(ntu.CROSS_SUBJECT_TRAIN_120) == [
        1, 2, 4, 5, 8, 9, 13, 14, 15, 16, 17, 18, 19, 25, 27, 28, 31, 34, 35, 38, 45, 46, 47,
        49, 50, 52, 53, 54, 55, 56, 57, 58, 59, 70, 74, 78, 80, 81, 82, 83, 84, 85, 86, 89,
        91, 92, 93, 94, 95, 97, 98, 100, 103]


def test_inner_folds_keep_performers_and_setups_apart() -> None:
    groups = [f"P{p:03d}" for p in (1, 2, 3, 4, 5, 8, 9)]
    folds = ntu.fold_map(groups, "cross_subject", 60)
    assert folds["P003"] == 0  # P003 is not a training performer
    assert {g: f for g, f in folds.items() if f != 0} == {
        "P001": 1, "P002": 2, "P004": 3, "P005": 4, "P008": 5, "P009": 1}
    setups = ntu.fold_map([f"S{s:03d}" for s in range(1, 13)], "cross_setup", 120)
    assert [setups[f"S{s:03d}"] for s in range(1, 13)] == [0, 1, 0, 2, 0, 3, 0, 4, 0, 5, 0, 1]
    views = ntu.fold_map([f"S{s:03d}C{c:03d}" for s in (1, 2, 3) for c in (1, 2, 3)],
                         "cross_view", 60)
    assert views == {"S001C001": 0, "S001C002": 1, "S001C003": 1, "S002C001": 0,
                     "S002C002": 2, "S002C003": 2, "S003C001": 0, "S003C002": 3,
                     "S003C003": 3}  # cameras 2 and 3 train, inner folds by setup


def test_groups_are_the_units_of_each_protocol() -> None:
    s = ntu.Sample.parse("S017C003P040R002A058.skeleton")
    assert (s.group("cross_subject"), s.group("cross_setup"), s.group("cross_view")) == (
        "P040", "S017", "S017C003")


def test_splits() -> None:
    assert ntu.split_of("P001", "cross_subject", 60) == "train"
    assert ntu.split_of("P003", "cross_subject", 60) == "test"
    assert ntu.split_of("P045", "cross_subject", 60) == "test"
    assert ntu.split_of("P045", "cross_subject", 120) == "train"
    assert ntu.split_of("S001C001", "cross_view", 60) == "test"
    assert [ntu.split_of(f"S001C00{c}", "cross_view", 60) for c in (2, 3)] == ["train"] * 2
    assert ntu.split_of("S002", "cross_setup", 120) == "train"
    assert ntu.split_of("S031", "cross_setup", 120) == "test"


# --------------------------------------------------------------------------- SBU round trip
def test_files_made_from_sbu_give_the_sbu_frames(tmp_path: Path, sbu_set) -> None:
    made = _from_sbu(tmp_path / "ntu", sbu_set)
    spec = _spec(tmp_path / "ntu", min_track_frames=1, classes=list(range(50, 58)))
    assert spec.groups() == ["P001"]
    caps = spec.read_group("P001")
    assert len(caps) == len(made) == len(sbu_set)
    for cap in caps:
        src = made[cap.sequence_id.rsplit("/", 1)[1]]
        assert cap.sequence_id == f"ntu/P001/{cap.sequence_id.rsplit('/', 1)[1]}"
        np.testing.assert_array_equal(cap.positions, src.positions)
        assert cap.fps == 30.0 and cap.persons == ("A", "B")
        k = int(src.sequence_id.split("/")[2])
        assert cap.label == ntu.ACTIONS[49 + k]
        assert cap.repairs == []
    assert spec.kind_impl.frames_topology(spec).name == "kinect15"


def test_kinect25_kept_without_map(tmp_path: Path, sbu_set) -> None:
    cap = sbu_set[0]
    pos25 = gen.to_kinect25(cap.positions)
    gen.write(tmp_path / "S001C001P001R001A050.skeleton", gen.two_person_frames(pos25))
    spec = _spec(tmp_path, map_to=None, min_track_frames=1)
    out = spec.read_group("P001")[0]
    assert out.positions.shape == (cap.n_frames, 2, 25, 3)
    np.testing.assert_array_equal(out.positions, pos25.astype(np.float32))
    assert spec.kind_impl.frames_topology(spec).name == "kinect25"


def test_two_main_bodies_id_change_noise_and_missing_frames(tmp_path: Path, sbu_set,
                                                            caplog) -> None:
    cap = max(sbu_set, key=lambda c: c.n_frames)
    pos = gen.to_kinect25(cap.positions)
    n = len(pos)
    table = gen.table_body(n)
    frames = []
    for t in range(n):
        bodies = []
        if t not in (4, 5):  # person A not tracked in two frames
            bodies.append((101, pos[t, 0]))
        bodies.append((202 if t < n // 2 else 303, pos[t, 1]))  # B's id changes halfway
        bodies.append((909, table[t]))  # a table, tracked all along
        if t < 3:  # a passer-by seen in three frames
            bodies.append((808, pos[t, 0] + np.array([1.5, 0.0, 1.0])))
        frames.append(bodies)
    path = gen.write(tmp_path / "S001C001P001R001A058.skeleton", frames)
    two = ntu.two_people(ntu.read_skeleton(path))
    assert two.first == 0 and two.positions.shape == (n, 2, 25, 3)
    keep = [t for t in range(n) if t not in (4, 5)]
    f32 = two.positions.astype(np.float32)  # the values of the file, as the frames hold them
    np.testing.assert_array_equal(f32[keep, 0], pos[keep, 0].astype(np.float32))
    np.testing.assert_array_equal(f32[:, 1], pos[:, 1].astype(np.float32))
    np.testing.assert_allclose(two.positions[4, 0], pos[3, 0] + (pos[6, 0] - pos[3, 0]) / 3,
                               atol=1e-12)
    text = " | ".join(two.repairs)
    assert "person A missing in 2 of" in text
    assert "person B: 2 body ids joined (202, 303)" in text or \
        "person B: 2 body ids joined (303, 202)" in text
    assert f"{n} frame(s) with an extra body" in text
    assert "2 body id(s) judged noise" in text
    with caplog.at_level(logging.WARNING):
        caps = _spec(tmp_path).read_group("P001")
    assert len(caps) == 1 and caps[0].repairs == two.repairs
    assert "repaired: person A missing in 2 of" in caplog.text


def test_person_order_is_as_recorded(tmp_path: Path, sbu_set) -> None:
    """B listed first in the file is person A of the capture, whoever moves more."""
    cap = sbu_set[3]
    pos = gen.to_kinect25(cap.positions)
    frames = [[(2, pos[t, 1]), (1, pos[t, 0])] for t in range(len(pos))]
    path = gen.write(tmp_path / "S001C001P001R001A052.skeleton", frames)
    two = ntu.two_people(ntu.read_skeleton(path), min_track_frames=1)
    f32, pos = two.positions.astype(np.float32), pos.astype(np.float32)
    np.testing.assert_array_equal(f32[:, 0], pos[:, 1])
    np.testing.assert_array_equal(f32[:, 1], pos[:, 0])


def test_quarantine_keeps_the_group(tmp_path: Path, sbu_set, caplog) -> None:
    root = tmp_path / "ntu"
    made = _from_sbu(root, sbu_set[:4])
    names = sorted(made)
    # one take whose second person vanishes for good after frame 3: a long gap at the end
    pos = gen.to_kinect25(sbu_set[4].positions)
    frames = [[(1, pos[t, 0])] + ([(2, pos[t, 1])] if t < 3 else []) for t in range(len(pos))]
    gap = gen.write(root / _name(1, 1, 1, 1, 60), frames)
    gap = gap.rename(gap.with_suffix(".skeleton"))
    # one truncated file
    bad = root / f"{names[1]}.skeleton"
    bad.write_bytes(bad.read_bytes()[:-200])
    spec = _spec(root, min_track_frames=1, max_missing_frames=5)
    with caplog.at_level(logging.WARNING):
        caps = spec.read_group("P001")
    got = sorted(c.sequence_id.rsplit("/", 1)[1] for c in caps)
    assert got == [names[0], *names[2:]]
    lines = [r.getMessage() for r in caplog.records if "quarantined" in r.getMessage()]
    assert len(lines) == 2
    assert any(str(bad) in ln and "truncated" in ln for ln in lines)
    assert any(str(gap) in ln and "person B is missing in" in ln for ln in lines), lines


def test_missing_list_and_empty_files(tmp_path: Path, sbu_set, caplog) -> None:
    root = tmp_path / "ntu"
    made = sorted(_from_sbu(root, sbu_set[:3]))
    empty = gen.write(root / f"{_name(1, 1, 1, 1, 59)}.skeleton", [[] for _ in range(20)])
    listed = tmp_path / "missing.txt"
    listed.write_text(f"{made[0]}\n\n")
    spec = _spec(root, min_track_frames=1, missing_list=str(listed))
    assert made[0] not in {p.stem for p in spec.group_inputs("P001")}
    with caplog.at_level(logging.WARNING):
        caps = spec.read_group("P001")
    assert sorted(c.sequence_id.rsplit("/", 1)[1] for c in caps) == made[1:]
    assert f"quarantined: {empty}: no body in any frame" in caplog.text
    listed.write_text("S001C001P001R001A05\n")
    with pytest.raises(ConfigError, match=r"missing.txt:1: .* is not a sample name"):
        _spec(root, missing_list=str(listed)).groups()


def test_default_classes_follow_the_release(tmp_path: Path, sbu_set) -> None:
    pos = gen.two_person_frames(gen.to_kinect25(sbu_set[0].positions))
    for action in (1, 50, 60):
        gen.write(tmp_path / f"{_name(1, 1, 1, 1, action)}.skeleton", pos)
    spec = _spec(tmp_path)
    assert {s.action for s, _ in spec.kind_impl._settings(spec).samples()} == {50, 60}
    gen.write(tmp_path / f"{_name(18, 1, 45, 1, 106)}.skeleton", pos)
    gen.write(tmp_path / f"{_name(18, 1, 45, 1, 61)}.skeleton", pos)
    spec = _spec(tmp_path)
    assert {s.action for s, _ in spec.kind_impl._settings(spec).samples()} == {50, 60, 106}
    assert spec.groups() == ["P001", "P045"]
    # both train (NTU 120's list); inner folds by performer
    assert spec.fold_map() == {"P001": 1, "P045": 2}
    spec = _spec(tmp_path, protocol="cross_setup")
    assert spec.groups() == ["S001", "S018"]
    assert spec.fold_map() == {"S001": 0, "S018": 1}  # odd setup: the test part
    spec = _spec(tmp_path, protocol="cross_view", classes=["A001"])
    assert spec.groups() == ["S001C001"] and spec.fold_map() == {"S001C001": 0}
    assert spec.group_labels() == {"S001C001": frozenset({"drink_water"})}


def test_a_wide_person_of_two_is_kept(tmp_path: Path, sbu_set) -> None:
    """Judged noise (wider than tall), but the only other body: kept, and the repair said."""
    cap = max(sbu_set, key=lambda c: c.n_frames)
    pos = gen.to_kinect25(cap.positions)
    centre = pos[:, 1].mean(axis=(0, 1))
    pos[:, 1, :, 0] = (centre[0] + 10 * (pos[:, 1, :, 0] - centre[0])).astype(np.float32)
    path = gen.write(tmp_path / "S001C001P001R001A058.skeleton", gen.two_person_frames(pos))
    two = ntu.two_people(ntu.read_skeleton(path))
    np.testing.assert_array_equal(two.positions.astype(np.float32), pos.astype(np.float32))
    assert two.repairs == ["a body judged noise (short or wider than tall) kept as a person: "
                           "no other body to take"]
    one = gen.write(tmp_path / "S001C001P001R001A059.skeleton",
                    [[(5, pos[t, 0])] for t in range(len(pos))])
    with pytest.raises(CaptureError, match=r"1 body id\(s\) in the file, one person"):
        ntu.two_people(ntu.read_skeleton(one))


def test_read_capture_reads_one_file_as_the_ingest(tmp_path: Path, sbu_set) -> None:
    """``srbp query``'s reader: one .skeleton file, any name, the dataset's settings."""
    cap = sbu_set[2]
    path = gen.write(tmp_path / "new take.skeleton",
                     gen.two_person_frames(gen.to_kinect25(cap.positions)))
    spec = _spec(tmp_path / "library", min_track_frames=1)
    got = spec.kind_impl.read_capture(spec, [path], "new")
    assert got.sequence_id == "query/new" and got.label == ""
    np.testing.assert_array_equal(got.positions, cap.positions)
    with pytest.raises(ConfigError, match=r"one .skeleton file \(both people\), not 2"):
        spec.kind_impl.read_capture(spec, [path, path], "new")


# --------------------------------------------------------------------------- the scale data
def test_the_scale_benchmarks_files_are_the_generators_takes(tmp_path: Path) -> None:
    """``benchmarks/ntu_like.py`` (the data of ``bench_scale.py``): ``n`` files, one name each,
    read by the kind as the synthetic takes they were made from (kinect15 joints exactly, 30
    fps, the NTU mutual action of the class), both splits of the cross-subject protocol."""
    from benchmarks.ntu_like import ACTION_OF, generate, settings
    from srbp.datasets.synthetic import generate_group, groups

    files = generate(tmp_path / "ntu", 20)
    assert len(files) == len({f.name for f in files}) == 20
    assert generate(tmp_path / "ntu", 20) == files  # reused
    spec = _spec(tmp_path / "ntu", min_track_frames=1)
    sets = groups(settings(20))  # the generator's order: p01p02, p01p03, ...
    assert len(sets) == 3 and {s[:3] for s in sets} == {"p01"}
    source = {(ACTION_OF[cap.label], g): cap for g in sets
              for cap in generate_group(g, settings(20))}
    seen = 0
    for group in spec.groups():
        for cap in spec.read_group(group):
            name = cap.sequence_id.rsplit("/", 1)[1]
            action, count = int(name[17:20]), int(name[1:4]) - 1
            src = source[(action, sets[count])]
            np.testing.assert_array_equal(cap.positions, src.positions)
            assert cap.fps == 30.0 and 40 <= cap.n_frames <= 100
            assert cap.label == ntu.ACTIONS[action]
            seen += 1
    assert seen == 20
