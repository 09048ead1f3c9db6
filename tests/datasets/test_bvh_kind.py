"""Dataset kind ``bvh`` on the six real CMU takes: loading, units, T-pose, partner alignment,
closest approaches, the 18_01/19_01 world frames, one file with several ROOTs, round trip,
and the errors that need a dataset config (missing joints, short partners, ...)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from srbp.datasets import bvh as bvh_kind
from srbp.errors import CaptureError, ConfigError
from srbp.frames import read_captures, write_frames

REPO = Path(__file__).resolve().parents[2]
TAKES = {"s18s19": ("18_01", "19_01"), "s20s21": ("20_11", "21_11"),
         "s22s23": ("22_07", "23_07")}


def cmu_options(root: Path, **changes) -> dict:
    """The shipped CMU dataset config (config/cmu_pairs.yaml), root pointed at ``root``."""
    cfg = yaml.safe_load((REPO / "config" / "cmu_pairs.yaml").read_text())
    opts = dict(cfg["datasets"]["cmu"])
    opts["root"] = str(root)
    opts.update(changes)
    return opts


def settings(root: Path, **changes) -> bvh_kind.BvhSettings:
    return bvh_kind.BvhSettings.from_options("cmu", cmu_options(root, **changes))


def read_all(s: bvh_kind.BvhSettings) -> dict:
    return {g: c for g in s.groups() for c in bvh_kind.read_group(s, g)}


def _per_file(root: Path, take: str, topology: str, drop: list[int], fps: float | None = None):
    """One file alone, as a one-person sequence on its own topology."""
    opts = {"root": str(root), "topology": topology, "units": "cmu", "drop_frames": drop,
            "sequences": [{"sequence": "x", "group": "g", "label": "l", "file_A": f"{take}.bvh"}]}
    if fps:
        opts["fps"] = fps
    s = bvh_kind.BvhSettings.from_options("one", opts)
    return bvh_kind.read_group(s, "g")[0], s.output_topology


def test_config_reads_all_six_on_kinect15(cmu_root: Path) -> None:
    s = settings(cmu_root)
    assert s.groups() == ["s18s19", "s20s21", "s22s23"]
    assert s.output_topology.name == "kinect15"
    caps = read_all(s)
    for group, cap in caps.items():
        assert cap.positions.shape[1:] == (2, 15, 3)
        assert cap.fps == 15
        assert cap.persons == ("A", "B")
        assert cap.participants == tuple(f"s{t[:2]}" for t in TAKES[group])
        assert np.isfinite(cap.positions).all()
    # 120 fps -> 15 fps: one frame in eight (232 / 302 / 302 frames span 231 / 301 / 301 steps)
    assert {g: c.n_frames for g, c in caps.items()} == {"s18s19": 38, "s20s21": 29,
                                                        "s22s23": 38}
    assert {c.label for c in caps.values()} == {"handshake", "high_five", "comforting"}
    assert s.fold_map() == {"s18s19": 1, "s20s21": 2, "s22s23": 3}


@pytest.mark.parametrize("take", ["18_01", "19_01", "20_11", "21_11", "22_07", "23_07"])
def test_each_file_units_tpose_rigid(cmu_root: Path, take: str) -> None:
    """Hip height 0.8-1.1 m, no jump > 0.2 m between frames (T-pose gone), rigid bones."""
    amc = take == "18_01"
    cap, topo = _per_file(cmu_root, take, "cmu31_amc" if amc else "cmu31_mb",
                          [] if amc else [0], fps=120)
    pos = cap.positions[:, 0].astype(np.float64)
    assert cap.n_frames == 303 if take in ("18_01", "19_01", "22_07", "23_07") else 232
    hip = pos[:, topo.joint_index(topo.root[0]), 1]
    assert 0.8 <= np.median(hip) <= 1.1
    jumps = np.linalg.norm(np.diff(pos, axis=0), axis=-1)
    assert jumps.max() < 0.2
    lengths = np.linalg.norm(pos[:, topo.child_index] - pos[:, topo.parent_index], axis=-1)
    assert np.ptp(lengths, axis=0).max() < 5e-6  # float32 frames (metres): ~1e-7 relative
    if not amc:  # keeping the T-pose frame shows the jump the drop removes
        kept, _ = _per_file(cmu_root, take, "cmu31_mb", [], fps=120)
        assert np.linalg.norm(np.diff(kept.positions[:2, 0], axis=0), axis=-1).max() > 0.5


def _closest(cap, topo) -> tuple[float, str, str, int]:
    a = cap.positions[:, 0].astype(np.float64)
    b = cap.positions[:, 1].astype(np.float64)
    d = np.linalg.norm(a[:, :, None] - b[:, None, :], axis=-1)
    t, i, j = np.unravel_index(int(d.argmin()), d.shape)
    return float(d.min()), topo[0].joints[i], topo[1].joints[j], int(t)


def _pair(cmu_root: Path, group: str):
    """A MotionBuilder-style pair on its own 31 joints (no map), 120 fps, T-pose dropped."""
    a, b = TAKES[group]
    s = bvh_kind.BvhSettings.from_options("cmu", {
        "root": str(cmu_root), "topology": "cmu31_mb", "units": "cmu", "drop_frames": [0],
        "sequences": [{"sequence": "x", "group": group, "label": "l", "file_A": f"{a}.bvh",
                       "file_B": f"{b}.bvh"}]})
    t = s.output_topology
    return bvh_kind.read_group(s, group)[0], (t, t)


@pytest.mark.parametrize(("group", "distance", "joint_a", "joint_b"), [
    ("s20s21", 0.126, "RightHandIndex1", "RightHand"),   # high five: a hand joint of each
    ("s22s23", 0.149, "RightHandIndex1", "LeftArm"),     # a hand of 22 on 23's shoulder joint
])
def test_closest_approach(cmu_root: Path, group: str, distance: float, joint_a: str,
                          joint_b: str) -> None:
    cap, topo = _pair(cmu_root, group)
    d, ja, jb, _ = _closest(cap, topo)
    assert d == pytest.approx(distance, abs=0.0015)
    assert (ja, jb) == (joint_a, joint_b)


def test_handshake_worlds_differ_by_a_constant_shift(cmu_root: Path) -> None:
    """18_01 (CMU's amc2bvh) and 19_01 (MotionBuilder-style) are not in one world frame.

    Aligned as the README says (18_01 frame k = 19_01 frame k + 1), the two right hands move
    together during the shake (their vertical velocities correlate at 0.95, best at this
    alignment) but stay about 0.39 m apart along a constant vector, mostly along Z (the line
    between the subjects): a shift between the two conversions' world frames, not a gap in the
    motion. The reader does not correct it (nothing in the files says how).
    """
    opts = {"root": str(cmu_root), "topology": ["cmu31_mb", "cmu31_amc"], "units": "cmu",
            "map_to": "kinect15", "drop_frames": [0],
            "files": {"18_01.bvh": {"fps": 120, "drop_frames": []}},
            "sequences": [{"sequence": "x", "group": "g", "label": "l",
                           "file_A": "18_01.bvh", "file_B": "19_01.bvh"}]}
    s = bvh_kind.BvhSettings.from_options("cmu", opts)
    cap = bvh_kind.read_group(s, "g")[0]
    k = s.output_topology.joint_index("r_hand")
    ha = cap.positions[:, 0, k].astype(np.float64)
    hb = cap.positions[:, 1, k].astype(np.float64)
    shake = slice(75, 210)
    gap = ha[shake] - hb[shake]
    assert np.linalg.norm(gap, axis=1).min() > 0.3            # never closer than 0.3 m
    mean, std = gap.mean(axis=0), gap.std(axis=0)
    assert 0.33 < abs(mean[2]) < 0.45 and std.max() < 0.04    # constant, mostly along Z
    assert abs(mean[1]) < 0.05                                # same floor and up axis

    def corr(lag: int) -> float:
        va = np.diff(ha[75:210, 1])
        vb = np.diff(hb[75 + lag:210 + lag, 1])
        return float(np.corrcoef(va, vb)[0, 1])

    scores = {lag: corr(lag) for lag in range(-6, 7)}
    assert max(scores, key=scores.get) == 0 and scores[0] > 0.9


def _two_root_file(cmu_root: Path, out: Path) -> None:
    """20_11 and 21_11 written into one file with two ROOTs (joint names namespaced)."""
    parts = []
    motion = []
    for prefix, take in (("A:", "20_11"), ("B:", "21_11")):
        text = (cmu_root / f"{take}.bvh").read_text()
        head, tail = text.split("MOTION", 1)
        head = head.replace("HIERARCHY", "", 1)
        for kw in ("ROOT ", "JOINT "):
            head = head.replace(kw, kw + prefix)
        parts.append(head.strip("\r\n"))
        motion.append(tail.strip().splitlines()[2:])
    lines = [a.strip() + " " + b.strip() for a, b in zip(*motion, strict=True)]
    out.write_text("HIERARCHY\r\n" + "\r\n".join(parts) + "\r\nMOTION\r\nFrames: 233\r\n"
                   "Frame Time: .0083333\r\n" + "\r\n".join(lines) + "\r\n")


def test_one_file_with_two_roots_equals_two_files(cmu_root: Path, tmp_path: Path) -> None:
    two = tmp_path / "20_21_11.bvh"
    _two_root_file(cmu_root, two)
    base = {"topology": "cmu31_mb", "units": "cmu", "drop_frames": [0], "map_to": "kinect15"}
    one_file = bvh_kind.BvhSettings.from_options("d", {
        **base, "root": str(tmp_path),
        "sequences": [{"sequence": "x", "group": "g", "label": "l", "file": two.name}]})
    per_person = bvh_kind.BvhSettings.from_options("d", {
        **base, "root": str(cmu_root),
        "sequences": [{"sequence": "x", "group": "g", "label": "l", "file_A": "20_11.bvh",
                       "file_B": "21_11.bvh"}]})
    a = bvh_kind.read_group(one_file, "g")[0]
    b = bvh_kind.read_group(per_person, "g")[0]
    assert a.persons == b.persons == ("A", "B")
    np.testing.assert_array_equal(a.positions, b.positions)


def test_round_trip_through_frames_parquet(cmu_root: Path, tmp_path: Path) -> None:
    s = settings(cmu_root)
    caps = bvh_kind.read_group(s, "s20s21")
    path = write_frames(caps, tmp_path / "s20s21.parquet", s.output_topology)
    back = list(read_captures(path))
    assert [c.sequence_id for c in back] == ["cmu/s20s21/high_five"]
    np.testing.assert_array_equal(back[0].positions, caps[0].positions)
    np.testing.assert_array_equal(back[0].source_frames, caps[0].source_frames)
    assert back[0].persons == caps[0].persons


def test_offset_aligns_partners(cmu_root: Path) -> None:
    """offset_B = 1 on top of the T-pose drop: B's frame k+2 of the file meets A's k+1."""
    s = settings(cmu_root, fps_out=None, map_to="kinect15")
    base = bvh_kind.read_group(s, "s20s21")[0]
    seqs = [{"sequence": "x", "group": "g", "label": "l", "file_A": "20_11.bvh",
             "file_B": "21_11.bvh", "offset_B": 1}]
    shifted = bvh_kind.read_group(settings(cmu_root, fps_out=None, sequences=seqs), "g")[0]
    assert shifted.n_frames == base.n_frames - 1
    np.testing.assert_array_equal(shifted.positions[:, 0], base.positions[:-1, 0])
    np.testing.assert_array_equal(shifted.positions[:, 1], base.positions[1:, 1])
    assert shifted.repairs == ["20_11.bvh: last 1 frame(s) beyond the shortest partner's "
                               "recording left out"]


# --------------------------------------------------------------------------- errors
def _copy(cmu_root: Path, tmp_path: Path, edit=None, take: str = "21_11") -> Path:
    for t in ("20_11", "21_11"):
        (tmp_path / f"{t}.bvh").write_bytes((cmu_root / f"{t}.bvh").read_bytes())
    if edit:
        p = tmp_path / f"{take}.bvh"
        p.write_bytes(edit(p.read_bytes().decode()).encode())
    return tmp_path


def _pair_settings(root: Path, **seq) -> bvh_kind.BvhSettings:
    entry = {"sequence": "x", "group": "g", "label": "l", "file_A": "20_11.bvh",
             "file_B": "21_11.bvh", **seq}
    return bvh_kind.BvhSettings.from_options("d", {
        "root": str(root), "topology": "cmu31_mb", "units": "cmu", "drop_frames": [0],
        "map_to": "kinect15", "sequences": [entry]})


def test_error_joint_the_topology_needs(cmu_root: Path, tmp_path: Path) -> None:
    root = _copy(cmu_root, tmp_path, lambda t: t.replace("RightHand\r", "RightPalm\r"))
    with pytest.raises(CaptureError) as info:
        bvh_kind.read_group(_pair_settings(root), "g")
    msg = str(info.value)
    assert msg.startswith(f"{root / '21_11.bvh'}:2: the hierarchy of ROOT 'Hips' lacks joints: "
                          "map cmu31_mb-to-kinect15 needs 'RightHand'")


def test_error_partner_shorter_than_offset(cmu_root: Path, tmp_path: Path) -> None:
    root = _copy(cmu_root, tmp_path)
    with pytest.raises(CaptureError, match=r"21_11\.bvh: partner file too short: offset 232 of "
                                           r"person B .* needs at least 233 frames, the file "
                                           r"has 232 after drop_frames"):
        bvh_kind.read_group(_pair_settings(root, offset_B=232), "g")


def test_error_partners_at_different_rates(cmu_root: Path, tmp_path: Path) -> None:
    root = _copy(cmu_root, tmp_path, lambda t: t.replace("Frame Time: .0083333",
                                                         "Frame Time: 0.033333"))
    with pytest.raises(CaptureError, match=r"different frame rates \(20_11\.bvh 120 fps, "
                                           r"21_11\.bvh 30 fps\)"):
        bvh_kind.read_group(_pair_settings(root), "g")


def test_error_drop_frames_outside_file(cmu_root: Path, tmp_path: Path) -> None:
    root = _copy(cmu_root, tmp_path)
    s = bvh_kind.BvhSettings.from_options("d", {
        **cmu_options(root), "sequences": [{"sequence": "x", "group": "g", "label": "l",
                                            "file_A": "20_11.bvh", "file_B": "21_11.bvh"}],
        "files": {"21_11.bvh": {"drop_frames": [0, 233]}}})
    with pytest.raises(CaptureError, match=r"21_11\.bvh:188: drop_frames names frame 233 but "
                                           r"the file holds 233 frames"):
        bvh_kind.read_group(s, "g")


def test_error_segment_outside_recording(cmu_root: Path, tmp_path: Path) -> None:
    root = _copy(cmu_root, tmp_path)
    with pytest.raises(CaptureError, match=r"segment 200\.\.300 of sequence 'x' .* outside"):
        bvh_kind.read_group(_pair_settings(root, start=200, stop=300), "g")


def test_error_two_roots_in_a_per_person_file(cmu_root: Path, tmp_path: Path) -> None:
    _two_root_file(cmu_root, tmp_path / "20_11.bvh")
    (tmp_path / "21_11.bvh").write_bytes((cmu_root / "21_11.bvh").read_bytes())
    with pytest.raises(CaptureError, match=r"20_11\.bvh: holds 2 ROOT hierarchies; a "
                                           r"per-person file"):
        bvh_kind.read_group(_pair_settings(tmp_path), "g")


def test_error_bad_file_names_the_file(cmu_root: Path, tmp_path: Path) -> None:
    root = _copy(cmu_root, tmp_path, lambda t: t.replace("Frames: 233", "Frames: 234"))
    with pytest.raises(CaptureError, match=r"21_11\.bvh:186: 'Frames: 234' but the MOTION "
                                           r"section holds 233 frame lines"):
        bvh_kind.read_group(_pair_settings(root), "g")


@pytest.mark.parametrize(("changes", "message"), [
    ({"units": None}, r"datasets\.cmu\.units: say the files' length unit"),
    ({"units": "furlong"}, r"datasets\.cmu\.units: unknown unit 'furlong'"),
    ({"topology": None, "map_to": None}, r"datasets\.cmu\.topology: name the files' skeleton "
                                         r"\(e\.g\. cmu31_mb\), or set map_to"),
    ({"map_to": None}, r"datasets\.cmu\.map_to: the topologies give different skeletons"),
    ({"fps_out": 0}, r"datasets\.cmu\.fps_out: must be a number > 0"),
    ({"drop_frames": [-1]}, r"datasets\.cmu\.drop_frames: must be a list of frame indices"),
    ({"manifest": "m.csv"}, r"datasets\.cmu: give the sequences either inline"),
    ({"colour": "red"}, r"datasets\.cmu: unknown setting\(s\) colour"),
    ({"files": {"18_01.bvh": {"fps": 120, "scale": 2}}},
     r"datasets\.cmu\.files\.18_01\.bvh: takes fps and drop_frames only"),
])
def test_config_errors(cmu_root: Path, changes: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        s = settings(cmu_root, **changes)
        bvh_kind.read_group(s, "s18s19")
        _ = s.output_topology


@pytest.mark.parametrize(("entry", "message"), [
    ({"group": "g", "label": "l", "file_A": "a.bvh"}, r"sequence '' must be letters"),
    ({"sequence": "x", "group": "g", "file_A": "a.bvh"}, r"\[0\]: no label"),
    ({"sequence": "x", "group": "g", "label": "l"}, r"no file: give 'file' or one file_<P>"),
    ({"sequence": "x", "group": "g", "label": "l", "file": "a", "file_A": "b"},
     r"either 'file' .* or file_<P>"),
    ({"sequence": "x", "group": "g", "label": "l", "file_A": "a", "offset_A": -1},
     r"offset_A must be an integer >= 0"),
    ({"sequence": "x", "group": "g", "label": "l", "file_A": "a", "offset_B": 1},
     r"person 'B' has offset/participant but no file_B"),
    ({"sequence": "x", "group": "g", "label": "l", "file_A": "a", "weight": 1},
     r"unknown key 'weight'"),
])
def test_sequence_errors(cmu_root: Path, entry: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=r"datasets\.cmu\.sequences" + ".*" + message):
        _ = settings(cmu_root, sequences=[entry]).takes


# --------------------------------------------------------------------------- through the CLI
def test_cli_ingest_bad_file_exit_2_nothing_written(cmu_root: Path, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture) -> None:
    """`srbp ingest` of a group with a bad file: one line naming file and line, exit 2, no
    output; the other groups of the dataset still ingest."""
    import json

    from srbp.cli import main

    root = tmp_path / "takes"
    root.mkdir()
    for t in ("18_01", "19_01", "20_11", "21_11", "22_07", "23_07"):
        (root / f"{t}.bvh").write_bytes((cmu_root / f"{t}.bvh").read_bytes())
    bad = root / "21_11.bvh"
    bad.write_bytes(bad.read_bytes().replace(b"Frames: 233", b"Frames: 2330"))
    spec = json.dumps({"kind": "bvh", **cmu_options(root)})
    out = tmp_path / "frames" / "s20s21.parquet"
    rc = main(["ingest", "--dataset", "cmu", "--spec", spec, "--group", "s20s21",
               "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert err[-1] == (f"srbp ingest: error: {bad}:186: 'Frames: 2330' but the MOTION section "
                       "holds 233 frame lines")
    assert not out.exists()
    assert not out.parent.exists() or not any(out.parent.iterdir())  # no temporary left
    good = tmp_path / "frames" / "s22s23.parquet"
    assert main(["ingest", "--dataset", "cmu", "--spec", spec, "--group", "s22s23",
                 "--out", str(good)]) == 0
    caps = list(read_captures(good))
    assert [c.sequence_id for c in caps] == ["cmu/s22s23/comforting"]
    assert caps[0].positions.shape == (38, 2, 15, 3)


def test_manifest_gives_the_same_captures(cmu_root: Path, tmp_path: Path) -> None:
    """The sequences from a manifest CSV (srbp.datasets.manifest) equal the inline ones."""
    inline = settings(cmu_root)
    csv = tmp_path / "cmu.csv"
    csv.write_text(
        "sequence,group,label,file_A,participant_A,file_B,participant_B\n"
        "handshake,s18s19,handshake,18_01.bvh,s18,19_01.bvh,s19\n"
        "high_five,s20s21,high_five,20_11.bvh,s20,21_11.bvh,s21\n"
        "comforting,s22s23,comforting,22_07.bvh,s22,23_07.bvh,s23\n")
    opts = cmu_options(cmu_root, manifest=str(csv))
    opts.pop("sequences")
    from_csv = bvh_kind.BvhSettings.from_options("cmu", opts)
    assert from_csv.groups() == inline.groups()
    assert from_csv.fold_map() == inline.fold_map()
    for g in inline.groups():
        a, b = bvh_kind.read_group(inline, g)[0], bvh_kind.read_group(from_csv, g)[0]
        assert (a.sequence_id, a.label, a.participants) == (b.sequence_id, b.label,
                                                            b.participants)
        np.testing.assert_array_equal(a.positions, b.positions)
    assert from_csv.group_files("s20s21") == [cmu_root / "20_11.bvh", cmu_root / "21_11.bvh"]


def test_max_gap_s_with_dropped_frames(cmu_root: Path, tmp_path: Path) -> None:
    """Frames left out by drop_frames are a gap in the take's times: fps_out with max_gap_s
    shorter than it leaves the output frames inside it NaN, a longer one interpolates them;
    through srbp ingest."""
    import json

    from srbp.cli import main

    seqs = [{"sequence": "x", "group": "g", "label": "l", "file_A": "20_11.bvh",
             "file_B": "21_11.bvh"}]
    base = {"kind": "bvh", **cmu_options(cmu_root), "sequences": seqs, "files": {},
            "drop_frames": [0, 40, 41, 42, 43, 44, 45, 46, 47], "fps_out": 30}
    got = {}
    for gap in (None, 0.05, 0.1):
        spec = {**base} if gap is None else {**base, "max_gap_s": gap}
        out = tmp_path / f"{gap}.parquet"
        assert main(["ingest", "--dataset", "d", "--spec", json.dumps(spec), "--group", "g",
                     "--out", str(out)]) == 0
        (got[gap],) = read_captures(out)
    # file frames 39 and 48 are 9/120 = 0.075 s apart: output times 10/30 and 11/30 s after
    # frame 1 (file frames 41 and 45) fall in the gap
    nan = [k for k in range(got[0.05].n_frames) if np.isnan(got[0.05].positions[k]).any()]
    assert nan == [10, 11]
    np.testing.assert_array_equal(got[0.1].positions, got[None].positions)
    assert np.isfinite(got[None].positions).all()
    keep = [k for k in range(got[None].n_frames) if k not in nan]
    np.testing.assert_array_equal(got[0.05].positions[keep], got[None].positions[keep])


# --------------------------------------------------------------------------- reliability (issue 20)
def _set_token(line_no: int, col: int, value: str):
    """An edit of 1-based line ``line_no``: its token ``col`` replaced by ``value``."""
    def edit(text: str) -> str:
        lines = text.splitlines(keepends=True)
        body = lines[line_no - 1].rstrip("\r\n")
        parts = body.split()
        parts[col] = value
        lines[line_no - 1] = " ".join(parts) + lines[line_no - 1][len(body):]
        return "".join(lines)
    return edit


@pytest.mark.parametrize(("edit", "message"), [
    (_set_token(200, 0, "1e308"), r"21_11\.bvh:200: frame 12: value 1 \(Hips\.Xposition = "
     r"1e\+308\) is too large in magnitude: the positions overflow float32 metres$"),
    (_set_token(12, 1, "1e308"), r"21_11\.bvh:12: OFFSET of joint 'LeftUpLeg' \(1e\+308 file "
     r"units\) is too large in magnitude"),
    (_set_token(200, 0, "7e39"),  # finite in float64 and in metres, inf in float32
     r"21_11\.bvh:200: frame 12: value 1 \(Hips\.Xposition = 7e\+39\) is too large"),
])
def test_error_value_overflowing_float32_metres(cmu_root: Path, tmp_path: Path, edit,
                                                message: str) -> None:
    """Not inf coordinates with numpy's RuntimeWarning: one line naming file, line, frame."""
    import warnings

    root = _copy(cmu_root, tmp_path, edit)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "overflow encountered in cast"
        with pytest.raises(CaptureError, match=message):
            bvh_kind.read_group(_pair_settings(root), "g")


def test_a_large_value_that_fits_float32_metres_is_read(cmu_root: Path, tmp_path: Path) -> None:
    root = _copy(cmu_root, tmp_path, _set_token(200, 0, "1e38"))  # 5.6e36 m: finite float32
    cap = bvh_kind.read_group(_pair_settings(root), "g")[0]
    assert np.isfinite(cap.positions).all()


@pytest.mark.parametrize("frame_time", ["1e-300", "0", "-0.0083333", "1e300", "20"])
def test_error_frame_time_outside_the_bound(cmu_root: Path, tmp_path: Path,
                                            frame_time: str) -> None:
    root = _copy(cmu_root, tmp_path, lambda t: t.replace("Frame Time: .0083333",
                                                         f"Frame Time: {frame_time}"))
    with pytest.raises(CaptureError, match=r"21_11\.bvh:187: Frame Time \S+ s is outside "
                                           r"1e-05\.\.10 s \(set fps in the dataset config\)"):
        bvh_kind.read_group(_pair_settings(root), "g")
    lo, hi = bvh_kind.FRAME_TIME_RANGE
    assert (lo, hi) == (1e-5, 10.0)


def test_frame_time_ignored_when_fps_is_set(cmu_root: Path, tmp_path: Path) -> None:
    """A configured fps overrides the stated Frame Time, which is then not checked."""
    root = _copy(cmu_root, tmp_path, lambda t: t.replace("Frame Time: .0083333",
                                                         "Frame Time: 0"))
    s = bvh_kind.BvhSettings.from_options("d", {
        "root": str(root), "topology": "cmu31_mb", "units": "cmu", "drop_frames": [0],
        "map_to": "kinect15", "fps": 120,
        "sequences": [{"sequence": "x", "group": "g", "label": "l", "file_A": "20_11.bvh",
                       "file_B": "21_11.bvh"}]})
    assert bvh_kind.read_group(s, "g")[0].fps == 120


def _outside(cmu_root: Path, tmp_path: Path) -> tuple[Path, Path]:
    root, elsewhere = tmp_path / "takes", tmp_path / "elsewhere"
    root.mkdir()
    elsewhere.mkdir()
    (root / "20_11.bvh").write_bytes((cmu_root / "20_11.bvh").read_bytes())
    (elsewhere / "21_11.bvh").write_bytes((cmu_root / "21_11.bvh").read_bytes())
    return root, elsewhere


def _outside_settings(root: Path, file_b: str, **more) -> bvh_kind.BvhSettings:
    return bvh_kind.BvhSettings.from_options("d", {
        "root": str(root), "topology": "cmu31_mb", "units": "cmu", "drop_frames": [0],
        "map_to": "kinect15", **more,
        "sequences": [{"sequence": "x", "group": "g", "label": "l", "file_A": "20_11.bvh",
                       "file_B": file_b}]})


def test_error_file_outside_the_root(cmu_root: Path, tmp_path: Path) -> None:
    root, elsewhere = _outside(cmu_root, tmp_path)
    for name in ("../elsewhere/21_11.bvh", str(elsewhere / "21_11.bvh")):
        with pytest.raises(CaptureError, match=r"21_11\.bvh: file of sequence 'x' is outside "
                           rf"the dataset root {root}; set allow_outside_root: true to read "
                           "it$"):
            bvh_kind.read_group(_outside_settings(root, name), "g")
    (root / "21_11.bvh").symlink_to(elsewhere / "21_11.bvh")
    with pytest.raises(CaptureError, match=rf"is a link to {elsewhere / '21_11.bvh'}, outside "
                                           "the dataset root"):
        bvh_kind.read_group(_outside_settings(root, "21_11.bvh"), "g")
    # allowed: the same frames as from inside the root
    allowed = bvh_kind.read_group(_outside_settings(root, "21_11.bvh",
                                                    allow_outside_root=True), "g")[0]
    (root / "21_11.bvh").unlink()
    (root / "21_11.bvh").write_bytes((cmu_root / "21_11.bvh").read_bytes())
    inside = bvh_kind.read_group(_outside_settings(root, "21_11.bvh"), "g")[0]
    np.testing.assert_array_equal(allowed.positions, inside.positions)


def test_error_file_outside_the_manifest_folder(cmu_root: Path, tmp_path: Path) -> None:
    root, _ = _outside(cmu_root, tmp_path)
    (root / "m.csv").write_text("sequence,group,label,file_A,file_B\n"
                                "x,g,l,20_11.bvh,../elsewhere/21_11.bvh\n")
    opts = {"topology": "cmu31_mb", "units": "cmu", "drop_frames": [0], "map_to": "kinect15",
            "manifest": str(root / "m.csv")}
    s = bvh_kind.BvhSettings.from_options("d", opts)
    assert s.groups() == ["g"]  # the group is listed; reading it is the error
    with pytest.raises(CaptureError, match="is outside the dataset root"):
        bvh_kind.read_group(s, "g")
    s = bvh_kind.BvhSettings.from_options("d", {**opts, "allow_outside_root": True})
    assert bvh_kind.read_group(s, "g")[0].n_frames > 0


# --------------------------------------------------------------------------- recognised topology
def test_topology_recognised_from_the_joint_names(cmu_root: Path, tmp_path: Path) -> None:
    """Without ``topology`` (``map_to`` set) each file gets the built-in topology its joints
    fit, cmu31_mb for the MotionBuilder-style files and cmu31_amc for 18_01: the captures of
    the shipped config's list, bit for bit, also through ``srbp ingest``."""
    import json

    from srbp.cli import main

    opts = cmu_options(cmu_root)
    assert opts.pop("topology") == ["cmu31_mb", "cmu31_amc"]
    auto = bvh_kind.BvhSettings.from_options("cmu", opts)
    assert auto.topologies == () and auto.output_topology.name == "kinect15"
    listed = read_all(settings(cmu_root))
    for group, cap in read_all(auto).items():
        np.testing.assert_array_equal(cap.positions, listed[group].positions)
    outs = []
    for k, spec in enumerate((opts, cmu_options(cmu_root))):
        outs.append(tmp_path / f"{k}.parquet")
        assert main(["ingest", "--dataset", "cmu", "--spec", json.dumps({"kind": "bvh", **spec}),
                     "--group", "s18s19", "--out", str(outs[-1])]) == 0
    (a,), (b,) = (list(read_captures(o)) for o in outs)
    np.testing.assert_array_equal(a.positions, b.positions)


def test_topology_recognition_errors(cmu_root: Path, tmp_path: Path) -> None:
    """Joints fitting no built-in topology, or several: one line listing them."""
    from srbp.datasets.skeleton import recognise_topology
    from srbp.errors import TopologyError
    from srbp.topology import load as load_topology

    mb, amc = load_topology("cmu31_mb").joints, load_topology("cmu31_amc").joints
    assert recognise_topology("d", mb, "kinect15").topology.name == "cmu31_mb"
    assert recognise_topology("d", amc, None).topology.name == "cmu31_amc"
    with pytest.raises(TopologyError, match=r"its joints fit several built-in topologies "
                                            r"\(cmu31_amc, cmu31_mb\); name one in topology"):
        recognise_topology("d", [*mb, *amc], "kinect15")
    bad = tmp_path / "20_11.bvh"
    bad.write_text((cmu_root / "20_11.bvh").read_text().replace("ROOT Hips", "ROOT Pelvis"))
    opts = cmu_options(tmp_path, sequences=[{"sequence": "x", "group": "g", "label": "l",
                                             "file": "20_11.bvh"}])
    opts.pop("topology")
    with pytest.raises(CaptureError, match=r"20_11\.bvh:\d+: ROOT 'Pelvis': its joints fit no "
                                           r"built-in topology that can be read and mapped to "
                                           r"kinect15 \(cmu31_amc, cmu31_mb, kinect15, "
                                           r"kinect25\); set topology"):
        bvh_kind.read_group(bvh_kind.BvhSettings.from_options("cmu", opts), "g")
