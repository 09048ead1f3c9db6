"""Topologies: the built-in kinect15, YAML files, and validation errors."""

from __future__ import annotations

from pathlib import Path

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
