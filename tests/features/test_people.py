"""Any number of people: three-person scenes built from real SBU people through RP, JD and SRBP
(values, column names), the frames writer/reader, extraction and the DTW loader; one person
through RP, JD and SRBP intra, and SRBP inter with one person a config error."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from srbp.cli import main
from srbp.datasets.sbu import read_group
from srbp.dtw import distance_matrix
from srbp.dtw.store import load_feature_sequences
from srbp.errors import ConfigError, InputError
from srbp.features import joint_distances, relative_positions, srbp
from srbp.features.extract import extract_group
from srbp.features.relations import srbp_columns
from srbp.frames import Capture, default_person_ids, person_labels, read_captures, write_frames

from .scenes import KINECT

THREE = ("A", "B", "C")


def three_person_captures(sbu_root: Path, n: int = 3, max_frames: int = 30) -> list[Capture]:
    """Real SBU two-person sequences of set s01s02 joined by person A of the matching sequence
    of s03s04 (same class), moved to stand 1.5 m behind the pair (farther from the camera,
    midway between them); frames cut to the shorter one and to ``max_frames`` (test time)."""
    first = read_group(sbu_root / "s01s02")
    others = {c.label: c for c in read_group(sbu_root / "s03s04")}
    out = []
    for cap in first[:: max(1, len(first) // n)][:n]:
        third = others[cap.label]
        T = min(cap.n_frames, third.n_frames, max_frames)
        torso = KINECT.joint_index("torso")
        pair = cap.positions[0, :, torso]
        shift = np.array([pair[:, 0].mean(), 0.0, pair[:, 2].max() + 1.5]) - np.array(
            [third.positions[0, 0, torso, 0], 0.0, third.positions[0, 0, torso, 2]])
        extra = third.positions[:T, :1] + shift.astype(np.float32)
        pos = np.concatenate([cap.positions[:T], extra], axis=1)
        out.append(Capture(cap.sequence_id.replace("sbu/", "three/"), "three", "s01s02s03",
                           cap.label, pos, cap.source_frames[:T], cap.fps,
                           participants=(*cap.participants, third.participants[0])))
    return out


@pytest.fixture(scope="module")
def scene3(sbu_root: Path) -> list[Capture]:
    return three_person_captures(sbu_root)


def test_default_person_ids() -> None:
    assert default_person_ids(3) == THREE
    ids = default_person_ids(30)
    assert ids[25:] == ("Z", "AA", "AB", "AC", "AD") and len(set(ids)) == 30
    assert default_person_ids(26 + 26 * 26 + 1)[-1] == "AAA"
    with pytest.raises(InputError, match=r"without '\.' or '~'"):
        person_labels(2, ["A", "B.1"])


def test_column_names_for_three_people() -> None:
    inter = srbp_columns(KINECT, THREE, "limb", "inter")
    assert len(inter) == 3 * 36
    assert (inter[0], inter[35]) == ("A.head~B.head", "A.r_leg~B.r_leg")
    assert (inter[36], inter[72], inter[-1]) == ("A.head~C.head", "B.head~C.head",
                                                 "B.r_leg~C.r_leg")
    intra = srbp_columns(KINECT, THREE, "limb", "intra")
    assert len(intra) == 45 and intra[15] == "B.head~B.torso" and intra[30] == "C.head~C.torso"
    assert srbp_columns(KINECT, THREE, "limb", "all") == inter + intra
    assert len(srbp_columns(KINECT, THREE, "body", "inter")) == 3 * 196


def test_three_people_features_on_real_sbu(scene3: list[Capture]) -> None:
    """Every person pair X < Y gets its own block; the per-person and per-pair values that do
    not depend on the third person (RP, JD) equal those of the two-person scene."""
    cap = scene3[0]
    pos = cap.positions.astype(np.float64)
    T = len(pos)
    rp3, rp_cols = relative_positions(pos, KINECT)
    rp2, _ = relative_positions(pos[:, :2], KINECT)
    assert rp3.shape == (T, 3 * 42) and rp_cols[84] == "C.neck-head.x"
    np.testing.assert_array_equal(rp3[:, :84], rp2)
    jd3, jd_cols = joint_distances(pos, KINECT)
    jd2, jd2_cols = joint_distances(pos[:, :2], KINECT)
    assert jd3.shape == (T, 45 * 44 // 2)
    where = {c: k for k, c in enumerate(jd_cols)}
    np.testing.assert_array_equal(jd3[:, [where[c] for c in jd2_cols]], jd2)
    assert "A.r_hand~C.l_hand" in where and "B.head~C.head" in where
    values, cols = srbp(pos, KINECT, level="limb", pairs="all")
    assert cols[36] == "A.head~C.head" and cols[108] == "A.head~A.torso"
    assert values.shape == (T, 3 * 36 + 3 * 15) and np.isfinite(values).all()
    blocks = {pair: values[:, k * 36:(k + 1) * 36] for k, pair in enumerate(["AB", "AC", "BC"])}
    # the third person stands 1.5 m behind: the pair's own relations dominate its blocks
    assert blocks["AB"].mean() > blocks["AC"].mean() and blocks["AB"].mean() > blocks["BC"].mean()
    assert (blocks["AC"] > 0).any() and (blocks["BC"] > 0).any()


def test_three_people_through_frames_extraction_and_dtw(scene3, tmp_path: Path) -> None:
    frames = write_frames(scene3, tmp_path / "frames" / "g.parquet", KINECT)
    back = list(read_captures(frames))
    assert [c.persons for c in back] == [THREE] * len(scene3)
    for a, b in zip(scene3, back, strict=True):
        np.testing.assert_array_equal(a.positions, b.positions)
    out = {}
    for name, spec in {"srbp_limb": {"kind": "srbp", "level": "limb", "pairs": "inter"},
                       "jd": {"kind": "jd"}, "rp": {"kind": "rp"}}.items():
        res = extract_group(frames, tmp_path / name / "g.parquet", name, spec)
        out[name] = res
        assert res.n_features == {"srbp_limb": 108, "jd": 990, "rp": 126}[name]
    table = pq.read_table(out["srbp_limb"].path)
    assert table.column_names[2:5] == ["A.head~B.head", "A.head~B.torso", "A.head~B.l_arm"]
    assert "B.r_leg~C.r_leg" in table.column_names
    ids, seqs, excluded = load_feature_sequences([out["srbp_limb"].path])
    assert len(ids) == len(scene3) and not excluded and seqs[0].shape[1] == 108
    D = distance_matrix(seqs)
    off_diagonal = D[~np.eye(len(D), dtype=bool)]
    assert D.shape == (len(ids), len(ids)) and np.isfinite(D).all() and (off_diagonal > 0).all()


def test_person_order_survives_the_frames_file(tmp_path: Path) -> None:
    """Person ids are kept in the capture's order (not sorted), also past Z."""
    rng = np.random.default_rng(5)
    pos = rng.normal(size=(3, 28, 15, 3)).astype(np.float32)
    many = Capture("d/g/c/1", "d", "g", "c", pos, np.arange(3), 15.0)
    assert many.persons[-2:] == ("AA", "AB")
    odd = Capture("d/g/c/2", "d", "g", "c", pos[:, :3], np.arange(3), 15.0,
                  persons=("p10", "p2", "p1"))
    path = write_frames([many, odd], tmp_path / "g.parquet", KINECT)
    back = {c.sequence_id: c for c in read_captures(path)}
    assert back["d/g/c/1"].persons == many.persons
    assert back["d/g/c/2"].persons == ("p10", "p2", "p1")
    np.testing.assert_array_equal(back["d/g/c/1"].positions, pos)
    np.testing.assert_array_equal(back["d/g/c/2"].positions, pos[:, :3])
    with pytest.raises(InputError, match="3 people need as many distinct person ids"):
        Capture("d/g/c/3", "d", "g", "c", pos[:, :3], np.arange(3), 15.0, persons=("A", "B"))


def test_one_person(scene3, tmp_path: Path, capsys) -> None:
    """One person: RP, JD and SRBP intra work; SRBP inter is one clear config error, from the
    function, from the extraction and from the CLI (exit 2, nothing written)."""
    solo = [Capture(c.sequence_id, c.dataset, c.group, c.label, c.positions[:, 1:2],
                    c.source_frames, c.fps) for c in scene3]
    pos = solo[0].positions.astype(np.float64)
    assert relative_positions(pos, KINECT)[0].shape[1] == 42
    assert joint_distances(pos, KINECT)[0].shape[1] == 105
    intra, cols = srbp(pos, KINECT, pairs="intra")
    assert intra.shape[1] == 15 and cols[0] == "A.head~A.torso" and np.isfinite(intra).all()
    assert srbp(pos, KINECT, pairs="all")[1] == cols
    with pytest.raises(ConfigError, match="pairs: inter relates the parts of different people"):
        srbp(pos, KINECT, pairs="inter")
    frames = write_frames(solo, tmp_path / "solo.parquet", KINECT)
    res = extract_group(frames, tmp_path / "intra.parquet", "srbp_intra",
                        {"kind": "srbp", "pairs": "intra"})
    assert res.n_features == 15
    with pytest.raises(ConfigError, match=r"solo\.parquet: .*feature set srbp_limb: SRBP pairs: "
                                          r"inter .* has 1 person; use pairs: intra"):
        extract_group(frames, tmp_path / "inter.parquet", "srbp_limb", {"kind": "srbp"})
    argv = ["features", "--frames", str(frames), "--out", str(tmp_path / "cli.parquet"),
            "--kind", "srbp", "--level", "limb"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pairs: inter" in err[0] and "solo.parquet" in err[0]
    assert not (tmp_path / "cli.parquet").exists() and not (tmp_path / "inter.parquet").exists()
