"""Skeleton topologies as data: joints, bones (parent -> child), limb groups, root, vertical axis.

A topology is loaded from YAML, either one of the built-in files in ``srbp/topologies/`` (by
name, e.g. ``"kinect15"``) or a user's file (by path). The YAML keys are:

``name``
    identifier written into Parquet metadata.
``joints``
    ordered list of joint names; arrays of positions use this order on their joint axis.
``bones``
    list of ``[parent, child]`` joint pairs; bone ``k`` is named ``"parent-child"``.
``limbs``
    mapping of limb-group name to the list of bone names it contains (a partition of the bones
    is not required, but every bone named must exist).
``root``
    list of joints whose mean position is the root (e.g. the two hips).
``facing``
    two joints ``[a, b]``; the horizontal part of ``b - a`` is the body's lateral axis, which the
    RP normalisation turns to +X.
``vertical``
    the up axis, one of ``+X, -X, +Y, -Y, +Z, -Z``.

Built in (``builtin_names()``), each with the limb groups ``head, torso, l_arm, r_arm, l_leg,
r_leg`` (so SRBP ``level: limb`` works on any of them) and +Y up:

``kinect15``
    Kinect v1 / OpenNI 15 joints (SBU, the synthetic data); root = midpoint of the hips.
``kinect25``
    Kinect v2 / NTU RGB+D 25 joints, the SDK's ``JointType`` names and order (``SpineBase``,
    ``SpineMid``, ``Neck``, ``Head``, ``ShoulderLeft``, ...); root = midpoint of the hips.
``cmu31_mb``, ``cmu31_amc``
    the CMU mocap BVH skeleton, 31 joints in the files' HIERARCHY order, with the
    MotionBuilder-style names (``Hips``, ``LHipJoint``, ``LeftUpLeg``, ...) or CMU's own amc2bvh
    names (``hip``, ``lhipjoint``, ``lfemur``, ...); 20 bones (the BVH links of non-zero
    length, see the YAML files); root = the BVH root joint.

:func:`match_builtin` finds the built-in topologies a list of joint names (a BVH file's) covers.
Maps from one topology to another are in :mod:`srbp.topology_map`.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np

from srbp.errors import ConfigError, TopologyError
from srbp.io.yamlfile import load_yaml, parse_yaml

_AXES = {"X": 0, "Y": 1, "Z": 2}


@dataclass(frozen=True)
class Topology:
    """An immutable skeleton description.

    Attributes are plain tuples so a topology can be hashed and pickled (Dask ships it to
    workers). Index arrays (``parent_index``, ``child_index``, ...) are derived properties.
    """

    name: str
    joints: tuple[str, ...]
    bones: tuple[tuple[str, str], ...]
    limbs: tuple[tuple[str, tuple[str, ...]], ...]
    root: tuple[str, ...]
    facing: tuple[str, str]
    vertical: str
    source: str = field(default="", compare=False)

    # ----------------------------------------------------------------- derived names
    @property
    def bone_names(self) -> tuple[str, ...]:
        """Bone names ``"parent-child"`` in bone order."""
        return tuple(f"{p}-{c}" for p, c in self.bones)

    @property
    def limb_names(self) -> tuple[str, ...]:
        """Limb-group names in file order."""
        return tuple(name for name, _ in self.limbs)

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def n_bones(self) -> int:
        return len(self.bones)

    # ----------------------------------------------------------------- derived indices
    def joint_index(self, joint: str) -> int:
        """Position of ``joint`` on the joint axis; raises ``TopologyError`` if unknown."""
        try:
            return self.joints.index(joint)
        except ValueError:
            raise TopologyError(f"topology {self.name!r} has no joint {joint!r}") from None

    @property
    def parent_index(self) -> np.ndarray:
        """``(n_bones,)`` int64: joint index of each bone's parent."""
        return np.array([self.joint_index(p) for p, _ in self.bones], dtype=np.int64)

    @property
    def child_index(self) -> np.ndarray:
        """``(n_bones,)`` int64: joint index of each bone's child."""
        return np.array([self.joint_index(c) for _, c in self.bones], dtype=np.int64)

    @property
    def root_index(self) -> np.ndarray:
        """Joint indices averaged to give the root."""
        return np.array([self.joint_index(j) for j in self.root], dtype=np.int64)

    @property
    def facing_index(self) -> tuple[int, int]:
        return self.joint_index(self.facing[0]), self.joint_index(self.facing[1])

    @property
    def limb_of_bone(self) -> np.ndarray:
        """``(n_bones,)`` int64: index of the limb group containing each bone, -1 if none."""
        out = np.full(self.n_bones, -1, dtype=np.int64)
        names = self.bone_names
        for li, (_, bones) in enumerate(self.limbs):
            for b in bones:
                out[names.index(b)] = li
        return out

    @property
    def vertical_axis(self) -> int:
        """0, 1 or 2: the coordinate that points up (its sign is ``vertical_sign``)."""
        return _AXES[self.vertical[1]]

    @property
    def vertical_sign(self) -> float:
        return 1.0 if self.vertical[0] == "+" else -1.0

    # ----------------------------------------------------------------- identity
    def to_dict(self) -> dict:
        """The YAML content of this topology (round-trips through :func:`from_dict`)."""
        return {
            "name": self.name,
            "joints": list(self.joints),
            "bones": [list(b) for b in self.bones],
            "limbs": {k: list(v) for k, v in self.limbs},
            "root": list(self.root),
            "facing": list(self.facing),
            "vertical": self.vertical,
        }

    @property
    def digest(self) -> str:
        """Short content hash: two topologies with the same content share it.

        Order matters (joint order is the array layout, limb order the column order), so the
        hash is taken over :meth:`to_dict` as it is, not with sorted keys.
        """
        blob = json.dumps(self.to_dict()).encode()
        return hashlib.sha256(blob).hexdigest()[:12]


def _require(cond: bool, where: str, message: str) -> None:
    if not cond:
        raise TopologyError(f"{where}: {message}")


def from_dict(data: dict, source: str = "<dict>") -> Topology:
    """Build and validate a topology from its YAML content."""
    _require(isinstance(data, dict), source, "a topology file must hold a mapping")
    missing = {"name", "joints", "bones", "limbs", "root", "vertical"} - set(data)
    _require(not missing, source, f"missing keys: {', '.join(sorted(missing))}")
    joints = tuple(str(j) for j in data["joints"])
    _require(len(joints) >= 2, source, "at least two joints are needed")
    _require(len(set(joints)) == len(joints), source, "joint names must be unique")
    bones: list[tuple[str, str]] = []
    for k, b in enumerate(data["bones"]):
        _require(
            isinstance(b, (list, tuple)) and len(b) == 2, source, f"bone {k} is not [parent, child]"
        )
        p, c = str(b[0]), str(b[1])
        _require(p in joints, source, f"bone {k} names unknown joint {p!r}")
        _require(c in joints, source, f"bone {k} names unknown joint {c!r}")
        _require(p != c, source, f"bone {k} joins {p!r} to itself")
        bones.append((p, c))
    names = [f"{p}-{c}" for p, c in bones]
    _require(len(set(names)) == len(names), source, "bones must be unique")
    limbs_raw = data["limbs"]
    _require(isinstance(limbs_raw, dict) and limbs_raw, source, "limbs must be a non-empty mapping")
    limbs: list[tuple[str, tuple[str, ...]]] = []
    seen: set[str] = set()
    for lname, lbones in limbs_raw.items():
        lb = tuple(str(b) for b in lbones)
        _require(len(lb) > 0, source, f"limb {lname!r} is empty")
        for b in lb:
            _require(b in names, source, f"limb {lname!r} names unknown bone {b!r}")
            _require(b not in seen, source, f"bone {b!r} is in more than one limb")
            seen.add(b)
        limbs.append((str(lname), lb))
    root = tuple(str(j) for j in data["root"])
    _require(len(root) >= 1, source, "root needs at least one joint")
    for j in root:
        _require(j in joints, source, f"root names unknown joint {j!r}")
    facing = tuple(str(j) for j in data.get("facing", root))
    _require(len(facing) == 2, source, "facing must name two joints")
    for j in facing:
        _require(j in joints, source, f"facing names unknown joint {j!r}")
    vertical = str(data["vertical"]).upper()
    if len(vertical) == 1:
        vertical = "+" + vertical
    _require(
        len(vertical) == 2 and vertical[0] in "+-" and vertical[1] in _AXES,
        source,
        f"vertical must be one of +X -X +Y -Y +Z -Z, not {data['vertical']!r}",
    )
    return Topology(
        name=str(data["name"]),
        joints=joints,
        bones=tuple(bones),
        limbs=tuple(limbs),
        root=root,
        facing=(facing[0], facing[1]),
        vertical=vertical,
        source=source,
    )


def builtin_names() -> list[str]:
    """Names of the topologies shipped with the package."""
    folder = resources.files("srbp") / "topologies"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


@cache
def _load_builtin(name: str) -> Topology:
    text = (resources.files("srbp") / "topologies" / f"{name}.yaml").read_text()
    return from_dict(parse_yaml(text, f"builtin:{name}"), source=f"builtin:{name}")


def load(name_or_path: str | Path) -> Topology:
    """Return a topology: a built-in one by name (``"kinect15"``) or one from a YAML file."""
    key = str(name_or_path)
    if key in builtin_names():
        return _load_builtin(key)
    path = Path(key)
    if not path.exists() or path.is_dir():  # a FIFO or device: refused by load_yaml
        raise TopologyError(
            f"{key}: neither a built-in topology ({', '.join(builtin_names())}) nor a file"
        )
    try:
        data = load_yaml(path, "topology file")  # strict: duplicate keys, syntax errors and
        # alias bombs name the file and line
    except ConfigError as exc:
        raise TopologyError(f"{exc} (topology file)") from None
    return from_dict(data, source=str(path))


def match_builtin(joint_names: Iterable[str]) -> list[str]:
    """Built-in topologies whose joints are all among ``joint_names`` (e.g. the joints of a BVH
    file's HIERARCHY), most joints first; ``[]`` when none fits.

    ``match_builtin(["Hips", "LHipJoint", ...])`` gives ``["cmu31_mb"]`` for a MotionBuilder-style
    CMU file, ``["cmu31_amc"]`` for CMU's own amc2bvh names.
    """
    have = {str(j) for j in joint_names}
    fits = [load(n) for n in builtin_names()]
    fits = [t for t in fits if set(t.joints) <= have]
    return [t.name for t in sorted(fits, key=lambda t: (-t.n_joints, t.name))]
