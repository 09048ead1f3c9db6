"""BVH parser and forward kinematics: the six real CMU takes against bvhio, and made-up files
with every channel order, several ROOTs, end sites and mixed line ends against scipy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from benchmarks.benchlib import bvhio_positions
from srbp.io import bvh
from tests.conftest import CMU_TAKES
from tests.reliability.cases_bvh import nested_chain

CMU_UNIT_M = 0.0254 / 0.45  # 1 CMU skeleton unit = 1/0.45 inch = 5.644 cm


# --------------------------------------------------------------------------- real files
@pytest.fixture(scope="module")
def parsed(cmu_root: Path) -> dict[str, bvh.BvhFile]:
    return {t: bvh.parse(cmu_root / f"{t}.bvh") for t in CMU_TAKES}


def _bvhio_positions(path: Path) -> tuple[list[str], np.ndarray]:
    """World positions of every joint on every frame, computed by bvhio (float32 inside)."""
    pytest.importorskip("bvhio")
    return bvhio_positions(path)


def test_real_files_load(parsed: dict[str, bvh.BvhFile]) -> None:
    frames = {t: b.n_frames for t, b in parsed.items()}
    assert frames == {"18_01": 303, "19_01": 304, "20_11": 233, "21_11": 233, "22_07": 304,
                      "23_07": 304}
    for t, b in parsed.items():
        assert len(b.joint_names()) == 31, t
        assert len(b.joints) == 31 + 7, t  # seven end sites (toes, head, fingers, thumbs)
        assert len(b.roots) == 1
        assert b.values.shape == (b.n_frames, 6 + 30 * 3)
    assert parsed["18_01"].joint_names()[:3] == ("hip", "lhipjoint", "lfemur")
    assert parsed["20_11"].joint_names()[:3] == ("Hips", "LHipJoint", "LeftUpLeg")
    assert parsed["18_01"].frame_time == pytest.approx(0.033333)
    assert parsed["20_11"].frame_time == pytest.approx(0.0083333)


@pytest.mark.parametrize("take", CMU_TAKES)
def test_real_positions_equal_bvhio(cmu_root: Path, parsed: dict[str, bvh.BvhFile],
                                    take: str) -> None:
    """Every joint on every frame within 1e-4 m of bvhio's (float32) positions."""
    names, ref = _bvhio_positions(cmu_root / f"{take}.bvh")
    b = parsed[take]
    assert names == list(b.joint_names())
    ours = b.positions()
    assert ours.shape == ref.shape
    err = np.abs(ours - ref).max() * CMU_UNIT_M
    assert err < 1e-4, f"{take}: {err:.2e} m"


def test_real_hip_height_and_rigid_bones(parsed: dict[str, bvh.BvhFile]) -> None:
    for take, b in parsed.items():
        pos = b.positions(end_sites=True) * CMU_UNIT_M
        skip = 0 if take == "18_01" else 1  # the inserted T-pose frame
        hip = np.median(pos[skip:, 0, 1])
        assert 0.8 <= hip <= 1.1, (take, hip)
        parents = np.array([j.parent for j in b.joints])
        child = np.flatnonzero(parents >= 0)
        length = np.linalg.norm(pos[:, child] - pos[:, parents[child]], axis=-1)
        offsets = np.linalg.norm([b.joints[k].offset for k in child], axis=1) * CMU_UNIT_M
        # rigid: every bone keeps its OFFSET length on every frame (no position channels below
        # the root in these files)
        assert np.abs(length - offsets).max() < 1e-6, take
        assert np.ptp(length, axis=0).max() < 1e-6, take


def test_real_tpose_is_frame_zero(parsed: dict[str, bvh.BvhFile]) -> None:
    """The MotionBuilder-style files start with an inserted T-pose: a jump > 0.2 m after it."""
    for take, b in parsed.items():
        pos = b.positions() * CMU_UNIT_M
        jump = np.linalg.norm(np.diff(pos, axis=0), axis=-1).max(axis=1)
        if take == "18_01":
            assert jump.max() < 0.2
        else:
            assert jump[0] > 0.5 and jump[1:].max() < 0.2, take


# --------------------------------------------------------------------------- made-up files
ALL_ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]


def _skeleton_text(rng: np.random.Generator, n_frames: int, roots: int = 1,
                   joint_pos: bool = False) -> tuple[str, list[dict]]:
    """A BVH text with random offsets, every rotation order and shuffled root channels.

    Returns the text and the node list (name, parent, offset, channels) in file order.
    """
    nodes: list[dict] = []
    lines = ["HIERARCHY"]

    def add(name: str, parent: int, depth: int, kind: str, children: int) -> None:
        ind = "\t" * depth
        offset = rng.normal(0, 3, 3).round(4) if parent >= 0 else rng.normal(0, 1, 3).round(4)
        me = len(nodes)
        if kind == "end":
            nodes.append({"name": f"{nodes[parent]['name']}_end", "parent": parent,
                          "offset": offset, "channels": []})
            off = " ".join(map(str, offset))
            lines.extend([f"{ind}End Site", f"{ind}{{", f"{ind}\tOFFSET {off}", f"{ind}}}"])
            return
        order = ALL_ORDERS[me % 6]
        rot = [f"{a}rotation" for a in order]
        if kind == "root" or (joint_pos and me % 3 == 1):
            pos = [f"{a}position" for a in rng.permutation(list("XYZ"))]
            chans = list(rng.permutation(pos + rot)) if kind == "root" else pos + rot
            # keep the rotations' relative order as chosen (position channels may interleave)
            rest = iter(rot)
            chans = [c if c.endswith("position") else next(rest) for c in chans]
        else:
            chans = rot
        nodes.append({"name": name, "parent": parent, "offset": offset, "channels": chans})
        lines.append(f"{ind}{'ROOT' if kind == 'root' else 'JOINT'} {name}")
        lines.append(f"{ind}{{")
        lines.append(f"{ind}\tOFFSET {' '.join(map(str, offset))}")
        lines.append(f"{ind}\tCHANNELS {len(chans)} {' '.join(chans)}")
        for c in range(children):
            if depth >= 3:
                add("", me, depth + 1, "end", 0)
            else:
                add(f"{name}{c}", me, depth + 1, "joint", 2 if depth < 2 else 1)
        lines.append(f"{ind}}}")

    for r in range(roots):
        add(f"R{r}_", -1, 0, "root", 2)
    n_ch = sum(len(n["channels"]) for n in nodes)
    values = rng.uniform(-180, 180, (n_frames, n_ch)).round(4)
    lines += ["MOTION", f"Frames: {n_frames}", "Frame Time: 0.01"]
    lines += [" ".join(map(str, row)) for row in values]
    return "\n".join(lines) + "\n", nodes


def _reference_fk(nodes: list[dict], values: np.ndarray) -> np.ndarray:
    """Frame-by-frame FK with scipy rotations (intrinsic Euler in channel order)."""
    T = values.shape[0]
    out = np.zeros((T, len(nodes), 3))
    for t in range(T):
        col = 0
        world: list[tuple[np.ndarray, np.ndarray]] = []
        for k, n in enumerate(nodes):
            trans = np.array(n["offset"], float)
            axes, angles = "", []
            for ch in n["channels"]:
                v = values[t, col]
                col += 1
                if ch.endswith("position"):
                    trans["XYZ".index(ch[0])] = v
                else:
                    axes += ch[0]
                    angles.append(v)
            R = Rotation.from_euler(axes, angles, degrees=True).as_matrix() if axes else np.eye(3)
            if n["parent"] < 0:
                world.append((R, trans))
            else:
                Rp, pp = world[n["parent"]]
                world.append((Rp @ R, pp + Rp @ trans))
            out[t, k] = world[-1][1]
    return out


@pytest.mark.parametrize("joint_pos", [False, True])
def test_fk_any_channel_order_against_scipy(joint_pos: bool) -> None:
    rng = np.random.default_rng(3)
    text, nodes = _skeleton_text(rng, 7, roots=2, joint_pos=joint_pos)
    b = bvh.parse_text(text)
    assert [j.name for j in b.joints] == [n["name"] for n in nodes]
    assert [list(j.channels) for j in b.joints] == [n["channels"] for n in nodes]
    assert len(b.roots) == 2
    ref = _reference_fk(nodes, b.values)
    np.testing.assert_allclose(b.positions(end_sites=True), ref, atol=1e-9)
    # the positions without end sites are the same rows
    keep = [k for k, n in enumerate(nodes) if not n["name"].endswith("_end")]
    np.testing.assert_allclose(b.positions(), ref[:, keep], atol=1e-9)


def test_fk_any_channel_order_against_bvhio(tmp_path: Path) -> None:
    """bvhio reads one ROOT per file: compare a single-root file with every rotation order."""
    bvhio = pytest.importorskip("bvhio")
    rng = np.random.default_rng(11)
    text, _nodes = _skeleton_text(rng, 5, roots=1, joint_pos=True)
    path = tmp_path / "orders.bvh"
    path.write_text(text)
    root = bvhio.readAsHierarchy(str(path))
    layout = root.layout()
    ours = bvh.parse(path).positions()
    for f in range(5):
        root.loadPose(f)
        ref = np.array([tuple(j.PositionWorld) for j, _, _ in layout])
        np.testing.assert_allclose(ours[f], ref, atol=1e-5 * np.abs(ref).max())


def test_several_roots_and_subtrees() -> None:
    rng = np.random.default_rng(5)
    text, _nodes = _skeleton_text(rng, 3, roots=3)
    b = bvh.parse_text(text)
    assert len(b.roots) == 3
    subtrees = [b.subtree(r) for r in b.roots]
    assert sorted(k for s in subtrees for k in s) == list(range(len(b.joints)))
    for s, r in zip(subtrees, b.roots, strict=True):
        assert s[0] == r and all(b.joints[k].parent in s for k in s[1:])


def test_mixed_line_ends_and_braces_on_one_line() -> None:
    rng = np.random.default_rng(8)
    text, _ = _skeleton_text(rng, 4)
    ref = bvh.parse_text(text).positions()
    lines = text.split("\n")[:-1]
    ends = ["\r\n", "\n", "\r"]
    mixed = "".join(line + ends[k % 3] for k, line in enumerate(lines))
    np.testing.assert_array_equal(bvh.parse_text(mixed).positions(), ref)
    # '{' on the ROOT/JOINT line and spaces instead of tabs are fine too
    joined = text.replace("\n\t{", " {").replace("\t", "  ")
    np.testing.assert_array_equal(bvh.parse_text(joined).positions(), ref)


def test_frame_lines_counted_not_allocated() -> None:
    """A huge stated frame count is an error about the lines present, not a huge allocation."""
    rng = np.random.default_rng(1)
    text, _ = _skeleton_text(rng, 2)
    text = text.replace("Frames: 2", "Frames: 999999999999")
    with pytest.raises(bvh.CaptureError, match="holds 2 frame lines"):
        bvh.parse_text(text, "huge.bvh")


def test_end_site_names_and_offsets() -> None:
    text = """HIERARCHY
ROOT a
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
  End Site
  {
    OFFSET 0 1 0
  }
  End Site
  {
    OFFSET 0 0 2
  }
}
MOTION
Frames: 1
Frame Time: 0.5
1 2 3
"""
    b = bvh.parse_text(text)
    assert b.joint_names(end_sites=True) == ("a", "a_end", "a_end2")
    np.testing.assert_allclose(b.positions(end_sites=True)[0], [[1, 2, 3], [1, 3, 3], [1, 2, 5]])
    assert b.frame_time == 0.5 and b.first_frame_line == 18


# --------------------------------------------------------------------------- reliability (issue 20)
def _chain(depth: int) -> str:
    return nested_chain(depth, "\n")


def test_deep_nesting_is_an_error_not_a_recursion_error() -> None:
    b = bvh.parse_text(_chain(bvh.MAX_DEPTH))  # the deepest that is read
    assert len(b.joints) == bvh.MAX_DEPTH + 2
    assert b.positions(end_sites=True)[0, -1, 1] == bvh.MAX_DEPTH + 1
    for depth in (bvh.MAX_DEPTH + 1, 990, 5000):
        with pytest.raises(bvh.CaptureError, match=rf"^deep\.bvh:{5 + 4 * bvh.MAX_DEPTH + 1}: "
                           rf"joint 'j{bvh.MAX_DEPTH + 1}' is nested {bvh.MAX_DEPTH + 1} deep "
                           rf"below its ROOT; at most {bvh.MAX_DEPTH} levels are read$"):
            bvh.parse_text(_chain(depth), "deep.bvh")


@pytest.mark.parametrize(("old", "new", "message"), [
    ("OFFSET 0 1 0", "OFFSET 0 1_0 0", r"x\.bvh:8: OFFSET of joint 'j1': '1_0' is not a number"),
    ("Frame Time: 0.0083333", "Frame Time: 0.008_3",
     r"x\.bvh:\d+: Frame Time: '0\.008_3' is not a number"),
    ("Frame Time: 0.0083333", "Frame Time: \u0661", r"Frame Time: '\u0661' is not a number"),
    ("Frames: 1", "Frames: \u00b2", r"Frames: '\u00b2' is not a whole number"),
    ("CHANNELS 1 Zrotation", "CHANNELS \u00b9 Zrotation",
     r"CHANNELS of joint 'j1': count '\u00b9' is not a whole number"),
])
def test_python_number_extras_are_not_numbers(old: str, new: str, message: str) -> None:
    """``float('1_0')`` is 10 and ``'²'.isdigit()`` is true; the format has neither."""
    with pytest.raises(bvh.CaptureError, match=message):
        bvh.parse_text(_chain(2).replace(old, new, 1), "x.bvh")


@pytest.mark.parametrize("token", ["1_0", "\u0661", "\uff11"])
def test_motion_value_with_python_extras(token: str) -> None:
    text = _chain(2).rsplit("\n", 2)[0] + f"\n0 0 {token} 0 0\n"
    with pytest.raises(bvh.CaptureError, match=rf"x\.bvh:\d+: frame 0: value 3 "
                       rf"\(Hips\.Zposition\) is not a number: '{token}'$"):
        bvh.parse_text(text, "x.bvh")


def test_motion_line_with_a_non_ascii_space_is_read() -> None:
    text = _chain(2).rsplit("\n", 2)[0] + "\n0 0\u00a01.5 0 0\n"
    assert bvh.parse_text(text).values[0, 2] == 1.5
