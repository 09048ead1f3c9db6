"""Topologies: the built-ins (kinect15, kinect25, cmu31_mb, cmu31_amc, checked against the real
CMU files), YAML files, validation errors, and RP/JD/SRBP on each built-in."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from srbp import topology
from srbp.errors import TopologyError

KINECT_BONES = [
    "neck-head", "neck-torso", "neck-l_shoulder", "l_shoulder-l_elbow", "l_elbow-l_hand",
    "neck-r_shoulder", "r_shoulder-r_elbow", "r_elbow-r_hand", "torso-l_hip", "l_hip-l_knee",
    "l_knee-l_foot", "torso-r_hip", "r_hip-r_knee", "r_knee-r_foot",
]


def test_kinect15_content() -> None:
    t = topology.load("kinect15")
    assert t.joints[:3] == ("head", "neck", "torso") and t.n_joints == 15
    assert list(t.bone_names) == KINECT_BONES
    assert t.limb_names == ("head", "torso", "l_arm", "r_arm", "l_leg", "r_leg")
    limbs = dict(t.limbs)
    assert limbs["head"] == ("neck-head",)
    assert limbs["torso"] == (
        "neck-torso", "neck-l_shoulder", "neck-r_shoulder", "torso-l_hip", "torso-r_hip"
    )
    assert limbs["r_arm"] == ("r_shoulder-r_elbow", "r_elbow-r_hand")
    assert limbs["r_leg"] == ("r_hip-r_knee", "r_knee-r_foot")
    assert t.root == ("l_hip", "r_hip")
    assert (t.vertical_axis, t.vertical_sign) == (1, 1.0)
    assert t.limb_of_bone.tolist() == [0, 1, 1, 2, 2, 1, 3, 3, 1, 4, 4, 1, 5, 5]
    assert [t.joints[i] for i in t.parent_index[:3]] == ["neck", "neck", "neck"]
    assert "kinect15" in topology.builtin_names()


def test_file_round_trip(tmp_path: Path) -> None:
    t = topology.load("kinect15")
    data = t.to_dict()
    data["name"] = "custom"
    data["vertical"] = "-z"
    path = tmp_path / "custom.yaml"
    path.write_text(yaml.safe_dump(data))
    u = topology.load(path)
    assert u.name == "custom" and u.bones == t.bones and u.vertical == "-Z"
    assert (u.vertical_axis, u.vertical_sign) == (2, -1.0)
    assert u.digest != t.digest
    assert topology.from_dict(t.to_dict()) == t


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["bones"].append(["neck", "tail"]), "unknown joint 'tail'"),
        (lambda d: d["limbs"].update(extra=["neck-nose"]), "unknown bone 'neck-nose'"),
        (lambda d: d["limbs"].update(extra=["neck-head"]), "in more than one limb"),
        (lambda d: d.update(vertical="up"), "vertical must be one of"),
        (lambda d: d.update(root=["pelvis"]), "root names unknown joint"),
        (lambda d: d.pop("limbs"), "missing keys: limbs"),
        (lambda d: d["joints"].append("head"), "joint names must be unique"),
    ],
)
def test_validation_errors(tmp_path: Path, change, message: str) -> None:
    data = topology.load("kinect15").to_dict()
    change(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(TopologyError, match=message) as info:
        topology.load(path)
    assert str(path) in str(info.value)


def test_unknown_name() -> None:
    with pytest.raises(TopologyError, match="neither a built-in topology"):
        topology.load("no_such_topology")


# ---------------------------------------------------------------- the other built-in topologies
CMU_FILES = {"cmu31_amc": ["18_01.bvh"],
             "cmu31_mb": ["19_01.bvh", "20_11.bvh", "21_11.bvh", "22_07.bvh", "23_07.bvh"]}
LIMBS = ("head", "torso", "l_arm", "r_arm", "l_leg", "r_leg")


@pytest.mark.parametrize("name", ["kinect15", "kinect25", "cmu31_mb", "cmu31_amc"])
def test_builtin_limbs_root_vertical(name: str) -> None:
    t = topology.load(name)
    assert name in topology.builtin_names() and t.name == name
    assert t.limb_names == LIMBS
    assert (t.limb_of_bone >= 0).all(), "every bone belongs to a limb group"
    assert t.vertical == "+Y" and len(t.root) >= 1
    assert topology.from_dict(t.to_dict()) == t
    assert topology.match_builtin(t.joints) == [name]


def test_kinect25_is_the_sdk_joint_order() -> None:
    t = topology.load("kinect25")
    assert t.n_joints == 25 and t.n_bones == 24
    assert t.joints[:4] == ("SpineBase", "SpineMid", "Neck", "Head")
    assert t.joints[20:] == ("SpineShoulder", "HandTipLeft", "ThumbLeft", "HandTipRight",
                             "ThumbRight")
    # a tree: every joint but SpineBase is the child of exactly one bone
    children = [c for _, c in t.bones]
    assert sorted(children) == sorted(set(t.joints) - {"SpineBase"})


@pytest.mark.parametrize("name", ["cmu31_amc", "cmu31_mb"])
def test_cmu31_matches_the_real_hierarchies(cmu_root: Path, name: str) -> None:
    """Joint names and order are those of the files; every bone is a BVH parent -> child link
    of non-zero length and every link left out has a zero offset (the joints coincide)."""
    from .bvh_hierarchy import read_hierarchy

    t = topology.load(name)
    assert t.n_joints == 31 and t.n_bones == 20
    for fname in CMU_FILES[name]:
        names, parents, offsets = read_hierarchy(cmu_root / fname)
        assert tuple(names) == t.joints, fname
        links = {(p, c): offsets[k] for k, (c, p) in enumerate(zip(names, parents, strict=True))
                 if p is not None}
        assert set(t.bones) <= set(links), fname
        for link, off in links.items():
            assert (np.linalg.norm(off) > 0.1) == (link in t.bones), (fname, link)
        assert t.root == (names[0],), "the BVH root"


def test_cmu31_namings_are_one_skeleton(cmu_root: Path) -> None:
    """The two namings describe one skeleton: same parent structure joint for joint."""
    from .bvh_hierarchy import read_hierarchy

    amc, mb = topology.load("cmu31_amc"), topology.load("cmu31_mb")
    rename = dict(zip(amc.joints, mb.joints, strict=True))
    assert [(rename[p], rename[c]) for p, c in amc.bones] == list(mb.bones)
    assert [(k, tuple(rename[b.split("-")[0]] + "-" + rename[b.split("-")[1]] for b in v))
            for k, v in amc.limbs] == list(mb.limbs)
    _, pa, _ = read_hierarchy(cmu_root / "18_01.bvh")
    _, pm, _ = read_hierarchy(cmu_root / "19_01.bvh")
    assert [rename.get(p) for p in pa] == pm


def _kinect25_pose() -> np.ndarray:
    """A standing Kinect v2 body, metres, +Y up, facing +Z (left = +X)."""
    j = {
        "SpineBase": (0, 0.95, 0), "SpineMid": (0, 1.20, 0), "Neck": (0, 1.50, 0),
        "Head": (0, 1.65, 0), "SpineShoulder": (0, 1.43, 0),
        "ShoulderLeft": (0.18, 1.42, 0), "ElbowLeft": (0.25, 1.15, 0.05),
        "WristLeft": (0.29, 0.92, 0.10), "HandLeft": (0.30, 0.86, 0.11),
        "HandTipLeft": (0.31, 0.79, 0.12), "ThumbLeft": (0.28, 0.86, 0.15),
        "HipLeft": (0.09, 0.92, 0), "KneeLeft": (0.11, 0.50, 0.03), "AnkleLeft": (0.12, 0.08, 0),
        "FootLeft": (0.12, 0.03, 0.10),
    }
    for k, v in list(j.items()):
        if k.endswith("Left"):
            j[k[:-4] + "Right"] = (-v[0], v[1], v[2])
    t = topology.load("kinect25")
    return np.array([j[n] for n in t.joints], dtype=np.float64)


def _two_people(body: np.ndarray) -> np.ndarray:
    """``(3, 2, J, 3)``: ``body`` and a copy 1 m away turned to face it, three jittered frames."""
    rng = np.random.default_rng(3)
    turned = body * np.array([-1.0, 1.0, -1.0]) + np.array([0.0, 0.0, 1.0])
    pair = np.stack([body, turned])
    return np.stack([pair + rng.normal(scale=0.01, size=pair.shape) for _ in range(3)])


@pytest.mark.parametrize("name", ["kinect25", "cmu31_mb", "cmu31_amc"])
def test_features_run_on_each_topology(name: str, request: pytest.FixtureRequest) -> None:
    from srbp.features import joint_distances, relative_positions, srbp

    from .bvh_hierarchy import rest_pose

    t = topology.load(name)
    if name == "kinect25":
        body = _kinect25_pose()
    else:
        cmu_root = request.getfixturevalue("cmu_root")
        names, rest = rest_pose(cmu_root / CMU_FILES[name][0])
        body = rest[[names.index(j) for j in t.joints]] * 0.05644  # CMU units -> metres
        body[:, 1] -= body[:, 1].min()
    pos = _two_people(body)
    rp, rp_cols = relative_positions(pos, t)
    assert rp.shape == (3, 2 * t.n_bones * 3) and np.isfinite(rp).all()
    assert rp_cols[0] == f"A.{t.bone_names[0]}.x"
    jd, jd_cols = joint_distances(pos, t)
    assert jd_cols[0] == f"A.{t.joints[0]}~A.{t.joints[1]}"
    assert jd.shape == (3, 2 * t.n_joints * (2 * t.n_joints - 1) // 2) and np.isfinite(jd).all()
    for level, parts in (("limb", t.limb_names), ("body", t.bone_names)):
        values, cols = srbp(pos, t, level=level)
        assert values.shape == (3, len(parts) ** 2) and np.isfinite(values).all()
        assert (values > 0).any() and cols[0] == f"A.{parts[0]}~B.{parts[0]}"
        intra, _ = srbp(pos, t, level=level, pairs="intra")
        assert intra.shape == (3, 2 * len(parts) * (len(parts) - 1) // 2)
        assert np.isfinite(intra).all()
