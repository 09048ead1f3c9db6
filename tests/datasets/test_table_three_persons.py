"""A real-shaped three-person table dataset (people of the real SBU release combined, written
as a wide CSV table in millimetres, Z up) through the table reader and RP, JD and SRBP."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from srbp.datasets import sbu
from srbp.datasets import table as tb
from srbp.features import joint_distances, relative_positions, srbp
from srbp.topology import load as load_topology

TOPO = load_topology("kinect15")
JOINTS = TOPO.joints
#: (group, label): which SBU sequences give the trio (both people of the first, person A of
#: the second one placed 1.5 m to the side)
SOURCES = {"t1": ("s01s02", "01/001", "s03s04", "01/001"),
           "t2": ("s02s03", "04/001", "s05s02", "04/001")}


def three_person_sequences(sbu_root: Path) -> dict[str, np.ndarray]:
    """name -> (T, 3, J, 3) metres, +Y up: two SBU people plus a third from another set."""
    out = {}
    for name, (set_a, seq_a, set_c, seq_c) in SOURCES.items():
        _, pa_, _, _ = sbu.read_file(sbu_root / set_a / seq_a / "skeleton_pos.txt")
        _, pc, _, _ = sbu.read_file(sbu_root / set_c / seq_c / "skeleton_pos.txt")
        n = min(len(pa_), len(pc))
        third = pc[:n, :1] + np.array([1.5, 0.0, 0.0], np.float32)
        out[name] = np.concatenate([pa_[:n], third], axis=1).astype(np.float64)
    return out


def write_trio_table(root: Path, seqs: dict[str, np.ndarray]) -> dict:
    """Each sequence as ``<group>/<label>/<name>.csv``: wide, a header, mm, Z up."""
    persons = ("p1", "p2", "p3")
    head = ["frame", "t_ms"] + [f"{p}:{j}:{a}" for p in persons for j in JOINTS for a in "xyz"]
    for k, (name, pos) in enumerate(seqs.items()):
        # to the source convention: Z up (y_src = -z, z_src = y), millimetres
        src = np.stack([pos[..., 0], -pos[..., 2], pos[..., 1]], axis=-1) * 1000.0
        lines = [",".join(head)]
        for t in range(src.shape[0]):
            lines.append(",".join([str(t), f"{t * 1000 / 15:.1f}",
                                   *(repr(v) for v in src[t].reshape(-1).tolist())]))
        path = root / f"grp{k + 1}" / ("approaching", "pushing")[k] / f"{name}.csv"
        path.parent.mkdir(parents=True)
        path.write_text("\n".join(lines) + "\n")
    return {"root": str(root), "files": "{group}/{label}/{sequence}.csv",
            "coordinates": "{person}:{joint}:{axis}", "persons": list(persons),
            "columns": {"frame": "frame"}, "units": "mm", "up": "+z", "fps": 15}


def test_three_person_table_through_rp_jd_srbp(sbu_root, tmp_path):
    seqs = three_person_sequences(sbu_root)
    cfg = tb.TableSettings.from_options("trio", write_trio_table(tmp_path, seqs))
    assert tb.groups(cfg) == ["grp1", "grp2"]
    for group, name in (("grp1", "t1"), ("grp2", "t2")):
        (cap,) = tb.read_group(cfg, group, JOINTS)
        assert cap.persons == ("A", "B", "C") and cap.participants == ()
        np.testing.assert_allclose(cap.positions, seqs[name], atol=2e-6)
        pos = cap.positions.astype(np.float64)

        rp, _ = relative_positions(pos, TOPO)
        assert rp.shape == (cap.n_frames, 3 * TOPO.n_bones * 3) and np.isfinite(rp).all()
        rp_ab, _ = relative_positions(pos[:, :2], TOPO)
        np.testing.assert_array_equal(rp[:, : rp_ab.shape[1]], rp_ab)   # per person

        jd, jd_cols = joint_distances(pos, TOPO)
        assert jd.shape[1] == 45 * 44 // 2 and np.isfinite(jd).all()
        jd_ab, ab_cols = joint_distances(pos[:, :2], TOPO)
        idx = [jd_cols.index(c) for c in ab_cols]
        np.testing.assert_allclose(jd[:, idx], jd_ab, rtol=1e-12)
        assert any(c.startswith("A.") and "~C." in c for c in jd_cols)

        inter, cols = srbp(pos, TOPO, level="limb", pairs="inter")
        n_limbs = len(TOPO.limb_names)
        assert inter.shape[1] == 3 * n_limbs * n_limbs                  # A~B, A~C, B~C
        assert {c.split("~")[0][0] + c.split("~")[1][0] for c in cols} == {"AB", "AC", "BC"}
        assert np.isfinite(inter).all() and (inter >= 0).all()
        # the third person stands 1.5 m aside: more SRBP between A and B than with C
        ab = inter[:, [k for k, c in enumerate(cols) if c.startswith("A.") and "~B." in c]]
        bc = inter[:, [k for k, c in enumerate(cols) if c.startswith("B.") and "~C." in c]]
        assert ab.sum() > bc.sum()
        intra, _ = srbp(pos, TOPO, level="limb", pairs="intra")
        assert intra.shape[1] == 3 * n_limbs * (n_limbs - 1) // 2 and np.isfinite(intra).all()


@pytest.mark.parametrize("persons", [1])
def test_one_person_table(tmp_path, persons):
    pos = np.random.default_rng(1).uniform(-1, 1, (5, persons, len(JOINTS), 3))
    path = tmp_path / "g" / "solo" / "a.csv"
    path.parent.mkdir(parents=True)
    head = ["frame"] + [f"{j}.{a}" for j in JOINTS for a in "xyz"]
    path.write_text("\n".join([",".join(head)] + [
        ",".join([str(t), *map(repr, pos[t, 0].reshape(-1).tolist())]) for t in range(5)]))
    cfg = tb.TableSettings.from_options("one", {
        "root": str(tmp_path), "files": "{group}/{label}/{sequence}.csv",
        "coordinates": "{joint}.{axis}", "columns": {"frame": "frame"}, "fps": 30})
    (cap,) = tb.read_group(cfg, "g", JOINTS)
    assert cap.n_persons == 1
    jd, _ = joint_distances(cap.positions.astype(np.float64), TOPO)
    assert jd.shape[1] == 15 * 14 // 2
