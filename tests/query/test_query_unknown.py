"""``srbp query`` answers that say when they do not know, and ``--retarget``, on the real mini
library of ``tests/query/conftest.py`` (models trained by ``srbp model``)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from srbp.cli import main
from srbp.frames import read_captures, write_frames
from srbp.query import model as qm
from srbp.query.engine import Engine
from srbp.query.retarget import bone_lengths, retarget_positions
from srbp.topology import load as load_topology

CAPTURE = ("s01s02", "04", "001")  # a library sequence: pushing


def test_a_library_sequence_is_inside_and_answered(library, sbu_root, tmp_path, capsys):
    out = tmp_path / "a.json"
    assert main(["query", str(sbu_root.joinpath(*CAPTURE)), "--library", str(library),
                 "--dataset", "sbu", "--model", "jd+rp", "--k", "3", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert ("  answer: pushing (inside the library: nearest-neighbour distance at percentile "
            "0.0 jd, 0.0 rp)") in text.splitlines()
    assert "  probability: pushing " in text
    got = json.loads(out.read_text())[0]
    assert got["answer"] == got["prediction"] == "pushing" and got["inside_library"]
    assert got["nn_distance"] == {"jd": 0.0, "rp": 0.0}
    assert got["nn_distance_percentile"] == {"jd": 0.0, "rp": 0.0} and got["why"] == []
    for clf, pred in got["predictions"].items():
        assert sum(pred["probabilities"].values()) == pytest.approx(1.0), clf
    assert got["probability"] == got["predictions"]["svm_linear"]["probabilities"]["pushing"]
    meta = json.loads((library / "models" / "sbu" / "jd+rp" / "model.json").read_text())
    assert meta["format"] == qm.FORMAT and meta["unknown"]["max_nn_percentile"] == 99.0
    assert meta["unknown"]["nn_distance"]["arrays"] == ["library.nn_distance_0.npy",
                                                        "library.nn_distance_1.npy"]
    assert len(meta["classifiers"]["svm_rbf_dtw"]["calibration"]["A"]) == len(meta["classes"])


def test_a_capture_far_from_the_library_is_unknown(library, tmp_path, capsys):
    """Every library sequence of one set, its people three times as far apart: outside."""
    topo = load_topology("kinect15")
    caps = []
    for cap in read_captures(library / "frames" / "sbu" / "s01s03.parquet", topo):
        pos = cap.positions.copy()
        pos[:, 1] += np.array([3.0, 0.0, 0.0], dtype=np.float32)  # person B 3 m away
        cap.positions = pos
        caps.append(cap)
    far = write_frames(caps, tmp_path / "far.parquet", topo)
    out = tmp_path / "a.parquet"
    assert main(["query", "--frames", str(far), "--library", str(library), "--dataset", "sbu",
                 "--model", "jd", "--k", "2", "--out", str(out)]) == 0
    df = pd.read_parquet(out)
    assert len(df) == 2 * len(caps)
    assert (df["answer"] == "unknown").all() and not df["inside_library"].any()
    assert (df["nn_distance_percentile"] == 100.0).all()
    np.testing.assert_allclose(df.filter(like="probability_").sum(axis=1), 1.0)
    assert pq.read_schema(out).field("answer").metadata
    assert "  answer: unknown: outside the library (nearest-neighbour distance above " \
        "percentile 99)" in capsys.readouterr().out


def test_srbp_model_refuses_a_bad_threshold_in_one_line(library, tmp_path, capsys):
    spec = json.loads((library / "models" / "sbu" / "jd" / "model.json").read_text())
    rep = dict(spec["representations"][0], matrix=str(library / "dtw" / "sbu" / "jd"))
    assert main(["model", "--index", str(library / "index" / "sbu.parquet"), "--spec",
                 json.dumps({"dataset": "sbu", "evaluation": "jd", "representations": [rep]}),
                 "--out", str(tmp_path / "m"), "--min-probability", "1.5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--min-probability must be in 0..1" in err[0]


def test_retargeting_keeps_directions_and_root_and_sets_the_lengths():
    topo = load_topology("kinect15")
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(5, 2, topo.n_joints, 3))
    target = rng.uniform(0.1, 0.5, size=topo.n_bones)
    out = retarget_positions(pos, topo, target)
    np.testing.assert_allclose(bone_lengths(out, topo), np.broadcast_to(target, (5, 2, 14)))
    v0 = pos[..., topo.child_index, :] - pos[..., topo.parent_index, :]
    v1 = out[..., topo.child_index, :] - out[..., topo.parent_index, :]
    np.testing.assert_allclose(v1 / np.linalg.norm(v1, axis=-1, keepdims=True),
                               v0 / np.linalg.norm(v0, axis=-1, keepdims=True), atol=1e-12)
    np.testing.assert_allclose(out[..., topo.root_index, :].mean(-2),
                               pos[..., topo.root_index, :].mean(-2), atol=1e-12)


def test_query_retarget_sets_the_library_s_mean_skeleton(library, sbu_root, tmp_path):
    plain = Engine(library, "sbu", "jd.unordered", k=3)
    eng = Engine(library, "sbu", "jd.unordered", k=3, retarget=True)
    topo = eng.topology
    caps = [c for s in ("s01s02", "s01s03", "s02s01")
            for c in read_captures(library / "frames" / "sbu" / f"{s}.parquet", topo)]
    L = np.concatenate([bone_lengths(c.positions, topo).reshape(-1, topo.n_bones)
                        for c in caps])
    np.testing.assert_allclose(eng.bones, L.mean(axis=0), rtol=1e-6)
    a = eng.answer(sbu_root.joinpath(*CAPTURE))
    got = bone_lengths(a.features.capture.positions, topo)
    np.testing.assert_allclose(got, np.broadcast_to(eng.bones, got.shape), rtol=1e-5)
    b = plain.answer(sbu_root.joinpath(*CAPTURE))
    assert a.known["retargeted"] and not b.known["retargeted"]
    assert a.neighbours[0]["distance"] > 0.0 == b.neighbours[0]["distance"]
    out = tmp_path / "r.json"
    assert main(["query", str(sbu_root.joinpath(*CAPTURE)), "--library", str(library),
                 "--dataset", "sbu", "--model", "jd.unordered", "--retarget",
                 "--out", str(out)]) == 0
    got = json.loads(out.read_text())[0]
    assert got["retargeted"] and got["neighbours"][0]["distance"] == a.neighbours[0]["distance"]


def test_a_cmu_take_far_from_the_sbu_library_is_unknown(library, cmu_root, tmp_path, capsys):
    """The CMU high-five (two people walking past each other, a class SBU does not have),
    read with the CMU dataset entry of ``config/cmu_pairs.yaml``, against the real SBU mini
    library: outside the library, answered ``unknown``; with ``--retarget`` too."""
    from tests.conftest import REPO

    take = f"{cmu_root / '20_11.bvh'}+{cmu_root / '21_11.bvh'}"
    for extra in ([], ["--retarget"]):
        out = tmp_path / f"cmu{len(extra)}.json"
        assert main(["query", take, "--library", str(library), "--dataset", "sbu", "--model",
                     "jd.unordered", "--capture-spec",
                     str(REPO / "config" / "cmu_pairs.yaml") + ":cmu", "--out", str(out),
                     *extra]) == 0
        got = json.loads(out.read_text())[0]
        assert got["answer"] == "unknown" and not got["inside_library"], got["why"]
        assert got["nn_distance_percentile"]["jd"] == 100.0
        assert got["retargeted"] == bool(extra)
    assert "answer: unknown: outside the library" in capsys.readouterr().out
