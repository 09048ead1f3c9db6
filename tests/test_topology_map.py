"""Topology maps: built-in maps, YAML maps, the mean of several joints, NaN, errors, and the
CMU rest poses of the real files mapped on kinect15 (plausible bone lengths)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import yaml

from srbp import topology
from srbp.errors import ConfigError
from srbp.topology_map import builtin_map_names, load_map, map_from_dict

from .bvh_hierarchy import rest_pose
from .test_topology import _kinect25_pose

CMU_UNIT_M = 0.05644  # 1 CMU skeleton unit = 1/0.45 inch
KINECT15 = topology.load("kinect15")


def test_builtin_maps() -> None:
    assert builtin_map_names() == [
        "cmu31_amc-to-kinect15", "cmu31_mb-to-kinect15", "kinect25-to-kinect15"
    ]
    for source in ("cmu31_amc", "cmu31_mb", "kinect25"):
        m = load_map(source, "kinect15")
        assert m.source.name == source and m.target == KINECT15
        assert len(m.definition) == 15 and not m.is_identity
        assert set(m.source_joints) <= set(m.source.joints)
        assert map_from_dict(m.to_dict()) == m
    amc, mb = load_map("cmu31_amc", "kinect15"), load_map("cmu31_mb", "kinect15")
    rename = dict(zip(amc.source.joints, mb.source.joints, strict=True))
    assert [tuple(rename[s] for s in d) for d in amc.definition] == list(mb.definition)


def test_identity_and_topology_objects() -> None:
    m = load_map("kinect15", "kinect15")
    assert m.is_identity and m.origin == "identity"
    pos = np.random.default_rng(0).normal(size=(4, 2, 15, 3)).astype(np.float32)
    out = m.apply(pos)
    assert out.dtype == np.float32 and np.array_equal(out, pos)
    assert load_map(topology.load("kinect25"), KINECT15).name == "kinect25-to-kinect15"


def test_apply_takes_means_in_target_order() -> None:
    m = load_map("kinect25", "kinect15")
    src = topology.load("kinect25")
    rng = np.random.default_rng(1)
    pos = rng.normal(size=(5, 3, 25, 3))  # T, P (three people), J, xyz
    out = m.apply(pos)
    assert out.shape == (5, 3, 15, 3) and out.dtype == np.float64
    np.testing.assert_array_equal(out[:, :, 1], pos[:, :, src.joint_index("SpineShoulder")])
    amc = load_map("cmu31_amc", "kinect15")
    cmu = rng.normal(size=(2, 2, 31, 3))
    got = amc.apply(cmu)
    ji = amc.source.joint_index
    np.testing.assert_allclose(
        got[:, :, KINECT15.joint_index("torso")],
        (cmu[:, :, ji("hip")] + cmu[:, :, ji("upperback")]) / 2, rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        got[:, :, KINECT15.joint_index("l_hand")],
        (cmu[:, :, ji("lwrist")] + cmu[:, :, ji("lfingers")]) / 2, rtol=0, atol=1e-15)


def test_apply_by_joint_names_and_nan() -> None:
    """The input's joint axis can be in any order and hold more joints; a NaN source joint makes
    exactly the target joints that use it NaN."""
    m = load_map("cmu31_mb", "kinect15")
    names = [*reversed(m.source.joints), "Extra"]
    rng = np.random.default_rng(2)
    pos = rng.normal(size=(3, 1, len(names), 3))
    pos[1, 0, names.index("LeftHandIndex1"), 2] = np.nan
    out = m.apply(pos, joints=names)
    by_source_order = m.apply(pos[:, :, [names.index(j) for j in m.source.joints]])
    np.testing.assert_array_equal(out, by_source_order)
    bad = np.argwhere(np.isnan(out).any(axis=-1))
    assert bad.tolist() == [[1, 0, KINECT15.joint_index("l_hand")]]


def test_missing_joints_are_one_config_error() -> None:
    m = load_map("cmu31_mb", "kinect15")
    names = [j for j in m.source.joints if j not in ("LeftHand", "Head")]
    with pytest.raises(ConfigError) as info:
        m.apply(np.zeros((1, 1, len(names), 3)), joints=names, where="take.bvh")
    msg = str(info.value)
    assert msg.startswith("take.bvh: map cmu31_mb-to-kinect15 needs joint(s) ")
    assert "'Head'" in msg and "'LeftHand'" in msg and "\n" not in msg


def _write(tmp_path: Path, name: str, data: dict) -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_user_map_file(tmp_path: Path) -> None:
    """A user's topology and map, both YAML, the topology named relative to the map file."""
    rig = topology.load("kinect15").to_dict()
    rig["name"] = "rig"
    rig["joints"] = [f"j_{j}" for j in rig["joints"]]
    rig["bones"] = [[f"j_{a}", f"j_{b}"] for a, b in rig["bones"]]
    rig["limbs"] = {k: [f"j_{b.split('-')[0]}-j_{b.split('-')[1]}" for b in v]
                    for k, v in rig["limbs"].items()}
    rig["root"] = [f"j_{j}" for j in rig["root"]]
    rig["facing"] = [f"j_{j}" for j in rig["facing"]]
    (tmp_path / "topo").mkdir()
    _write(tmp_path / "topo", "rig.yaml", rig)
    joints = {j: f"j_{j}" for j in KINECT15.joints}
    joints["torso"] = ["j_neck", "j_l_hip", "j_r_hip"]
    path = _write(tmp_path, "rig-to-k15.yaml",
                  {"source": "topo/rig.yaml", "target": "kinect15", "joints": joints})
    m = load_map(tmp_path / "topo" / "rig.yaml", path)
    assert m.name == "rig-to-kinect15" and m.origin == str(path)
    pos = np.random.default_rng(4).normal(size=(2, 2, 15, 3))
    out = m.apply(pos)
    np.testing.assert_allclose(out[:, :, 2], pos[:, :, [1, 9, 12]].mean(axis=2), atol=1e-15)
    # the same map given inline (datasets.<name>.map_to as a mapping)
    inline = load_map(tmp_path / "topo" / "rig.yaml", {"target": "kinect15", "joints": joints})
    assert inline.definition == m.definition


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["joints"].pop("head"), r"target joint\(s\) 'head' of kinect15 are not "
                                            r"defined"),
        (lambda d: (d["joints"].pop("head"), d["joints"].pop("neck")), r"'head', 'neck'"),
        (lambda d: d["joints"].update(head="Nose"), r"source topology kinect25 has no "
                                                    r"joint\(s\) 'Nose'"),
        (lambda d: d["joints"].update(neck=["Neck", "Nose", "Chin"]), r"'Nose', 'Chin'"),
        (lambda d: d["joints"].update(tail="Head"), r"kinect15 has no joint\(s\) 'tail'"),
        (lambda d: d["joints"].update(head=[]), r"'head' must be a source joint name"),
        (lambda d: d["joints"].update(head=["Head", "Head"]), r"names a source joint twice"),
        (lambda d: d.update(target="kinect99"), r"target topology: kinect99: neither"),
        (lambda d: d.update(source="cmu31_mb"), r"written for source topology 'cmu31_mb'"),
        (lambda d: d.update(weights=1), r"unknown key\(s\) 'weights'"),
        (lambda d: d.pop("joints"), r"'joints' must map every target joint"),
    ],
)
def test_map_errors(tmp_path: Path, change, message: str) -> None:
    data = load_map("kinect25", "kinect15").to_dict()
    change(data)
    path = _write(tmp_path, "bad-map.yaml", data)
    with pytest.raises(ConfigError, match=message) as info:
        load_map("kinect25", path)
    assert str(info.value).startswith(f"{path}: ") and "\n" not in str(info.value)


def test_no_map_between_topologies() -> None:
    with pytest.raises(ConfigError, match="no map from topology kinect15 to kinect25"):
        load_map("kinect15", "kinect25")
    with pytest.raises(ConfigError, match="neither a built-in topology"):
        load_map("kinect25", "no_such_thing")


def test_unreadable_map_file(tmp_path: Path) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text("joints: [unclosed\n")
    with pytest.raises(ConfigError, match=f"{path}:2:1: not valid YAML"):
        load_map("kinect25", path)
    path.unlink()
    os.mkfifo(path)  # only regular files are read: a FIFO is refused, never waited on
    with pytest.raises(ConfigError, match=f"{path}: cannot read topology map: not a regular "
                       r"file \(a FIFO"):
        load_map("kinect25", path)


# ------------------------------------------------------------------ plausible mapped skeletons
def _bone_lengths(pos: np.ndarray) -> dict[str, float]:
    """Bone lengths of one kinect15 skeleton ``(15, 3)``, metres."""
    d = pos[KINECT15.child_index] - pos[KINECT15.parent_index]
    return dict(zip(KINECT15.bone_names, np.linalg.norm(d, axis=1), strict=True))


#: Plausible kinect15 bone lengths of an adult, metres (SBU's medians are 0.16-0.44 m).
PLAUSIBLE = {
    "neck-head": (0.12, 0.30), "neck-torso": (0.12, 0.32), "neck-l_shoulder": (0.10, 0.25),
    "l_shoulder-l_elbow": (0.22, 0.38), "l_elbow-l_hand": (0.18, 0.35),
    "torso-l_hip": (0.12, 0.35), "l_hip-l_knee": (0.33, 0.52), "l_knee-l_foot": (0.33, 0.52),
}


def _check_plausible(pos: np.ndarray, where: str) -> None:
    lengths = _bone_lengths(pos)
    for bone, (lo, hi) in PLAUSIBLE.items():
        for side in ("l_", "r_") if "l_" in bone else ("",):
            name = bone.replace("l_", side) if side else bone
            assert lo <= lengths[name] <= hi, (where, name, lengths[name])
    for bone in PLAUSIBLE:
        if "l_" in bone:  # left and right agree to 3 cm
            assert abs(lengths[bone] - lengths[bone.replace("l_", "r_")]) < 0.03, (where, bone)
    ji = KINECT15.joint_index
    height = pos[ji("head"), 1] - min(pos[ji("l_foot"), 1], pos[ji("r_foot"), 1])
    assert 1.2 < height < 1.9, (where, height)
    # anatomical left: up x (r_hip - l_hip) points forward, the way the toes point
    assert np.isfinite(pos).all()


@pytest.mark.parametrize(
    ("fname", "source"),
    [("18_01.bvh", "cmu31_amc"), ("19_01.bvh", "cmu31_mb"), ("20_11.bvh", "cmu31_mb"),
     ("21_11.bvh", "cmu31_mb"), ("22_07.bvh", "cmu31_mb"), ("23_07.bvh", "cmu31_mb")],
)
def test_cmu_rest_poses_map_to_plausible_kinect15(cmu_root: Path, fname: str, source: str):
    """Rest pose of each real file (offsets only, metres) on kinect15; the left/right labels
    keep the person's own sides (SBU's: checked in the module docstring of the maps)."""
    names, rest = rest_pose(cmu_root / fname)
    m = load_map(source, "kinect15")
    k15 = m.apply(rest[None, None] * CMU_UNIT_M, joints=names)[0, 0]
    _check_plausible(k15, fname)
    toes = rest[names.index(m.source.joints[5])] - rest[names.index(m.source.joints[4])]
    ji = KINECT15.joint_index
    forward = np.cross([0.0, 1.0, 0.0], k15[ji("r_hip")] - k15[ji("l_hip")])
    assert forward @ toes > 0, "l_/r_ are the person's own left and right"


def test_kinect25_pose_maps_to_plausible_kinect15() -> None:
    k15 = load_map("kinect25", "kinect15").apply(_kinect25_pose())
    _check_plausible(k15, "kinect25")


def test_cli_prints_maps(capsys) -> None:
    from srbp.cli import main

    assert main(["topology", "--list"]) == 0
    out = capsys.readouterr().out
    assert "cmu31_amc, cmu31_mb, kinect15, kinect25" in out and "kinect25-to-kinect15" in out
    assert main(["topology", "cmu31_mb", "--map", "kinect15"]) == 0
    printed = yaml.safe_load(capsys.readouterr().out)
    assert printed["joints"]["torso"] == ["Hips", "Spine"] and printed["source"] == "cmu31_mb"
    assert main(["topology", "kinect15", "--map", "kinect25"]) == 2
    assert "no map from topology kinect15 to kinect25" in capsys.readouterr().err


@pytest.mark.parametrize("fname", ["18_01.bvh", "19_01.bvh", "20_11.bvh", "21_11.bvh",
                                   "22_07.bvh", "23_07.bvh"])
def test_cmu_motion_maps_to_plausible_kinect15(cmu_root: Path, fname: str) -> None:
    """Every frame of each real take (the package's BVH reader), mapped on kinect15: plausible
    bone lengths, nearly constant over the take (a bone ending on a mean of joints may change
    by up to 2 cm), hips 0.7-1.0 m above the lower foot joint, resampled to SBU's 15 fps."""
    from srbp.io.bvh import parse
    from srbp.resample import resample_positions

    bvh = parse(cmu_root / fname)
    names = bvh.joint_names()
    (source,) = topology.match_builtin(names)
    pos = bvh.positions() * CMU_UNIT_M
    k15 = load_map(source, "kinect15").apply(pos[:, None], joints=names)[:, 0]
    for t in (0, len(k15) // 2, len(k15) - 1):
        _check_plausible(k15[t], f"{fname} frame {t}")
    d = k15[:, KINECT15.child_index] - k15[:, KINECT15.parent_index]
    lengths = np.linalg.norm(d, axis=-1)
    assert (lengths.max(axis=0) - lengths.min(axis=0)).max() < 0.02, fname
    ji = KINECT15.joint_index
    hips = k15[:, [ji("l_hip"), ji("r_hip")], 1].mean(axis=1)
    feet = k15[:, [ji("l_foot"), ji("r_foot")], 1].min(axis=1)
    assert 0.7 < np.median(hips - feet) < 1.0, fname
    out, times = resample_positions(k15[:, None], np.arange(len(k15)) / 120.0, 15)
    assert len(out) == (len(k15) - 1) // 8 + 1 and np.isfinite(out).all()
    np.testing.assert_allclose(times, np.arange(len(out)) / 15.0, atol=1e-12)
    np.testing.assert_allclose(out[:, 0], k15[::8], atol=1e-12)
