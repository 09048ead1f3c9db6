"""Models of the people-unordered protocol (SBU's): trained on ``<rep>.unordered`` matrices,
answering with DTW minimised over the query's person orders (:mod:`srbp.dtw.people`)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from srbp.cli import main
from srbp.query import model as qm
from srbp.query.engine import Engine

CAPTURE = "s03s04/04/001"  # pushing, from a set outside the library (conftest.SETS)


def swapped(src: Path, dest: Path) -> Path:
    """A copy of the SBU capture ``src`` with persons A and B exchanged (columns 2-46 and
    47-91 of every line of ``skeleton_pos.txt``)."""
    dest.mkdir(parents=True)
    lines = []
    for line in (src / "skeleton_pos.txt").read_text().splitlines():
        v = line.split(",")
        lines.append(",".join([v[0], *v[46:91], *v[1:46], *v[91:]]))
    (dest / "skeleton_pos.txt").write_text("\n".join(lines) + "\n")
    return dest


def test_unordered_model_answers_a_swapped_capture_as_the_original(library, sbu_root, tmp_path):
    original = sbu_root / CAPTURE
    other = swapped(original, tmp_path / "swapped" / "001")
    eng = Engine(library, "sbu", "jd.unordered", k=8)
    assert eng.model.meta["people"] == "unordered"
    a, b = eng.answer(original), eng.answer(other)
    assert [n["sequence_id"] for n in a.neighbours] == [n["sequence_id"] for n in b.neighbours]
    np.testing.assert_allclose([n["distance"] for n in a.neighbours],
                               [n["distance"] for n in b.neighbours], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(a.distances[0], b.distances[0], rtol=1e-9, atol=1e-12)
    for clf in a.predictions:
        assert a.predictions[clf]["label"] == b.predictions[clf]["label"]
        np.testing.assert_allclose(list(a.predictions[clf]["decision"].values()),
                                   list(b.predictions[clf]["decision"].values()),
                                   rtol=1e-8, atol=1e-10)
    # the ordering that matched is the other one for the swapped copy
    orders = {(n["person_order"], m["person_order"])
              for n, m in zip(a.neighbours, b.neighbours, strict=True)}
    assert orders <= {("as recorded", "A=B,B=A"), ("A=B,B=A", "as recorded")}
    # a file-order model tells them apart (the test can fail)
    ordered = Engine(library, "sbu", "jd", k=8)
    da, db = ordered.answer(original).distances[0], ordered.answer(other).distances[0]
    assert not np.allclose(da, db)
    np.testing.assert_allclose(a.distances[0], np.minimum(da, db), rtol=1e-9)  # min over orders


def test_unordered_library_member_has_its_stored_unordered_row(library, sbu_root):
    from srbp.evaluate.inputs import read_matrix

    eng = Engine(library, "sbu", "jd.unordered", k=3)
    seq = "sbu/s01s03/06/001"
    a = eng.answer(sbu_root / "s01s03" / "06" / "001")
    assert a.neighbours[0]["sequence_id"] == seq and a.neighbours[0]["distance"] == 0.0
    ids, D = read_matrix(library / "dtw" / "sbu" / "jd.unordered")
    np.testing.assert_allclose(a.distances[0], D[ids.index(seq)], rtol=1e-9, atol=1e-9)


def test_unordered_model_of_a_fold_matches_srbp_evaluate(library, tmp_path):
    """Trained on folds 3 and 4 of the unordered matrix, the model predicts fold 1 as srbp
    evaluate's cross-validation of that matrix does."""
    idx = library / "index" / "sbu.parquet"
    mat = str(library / "dtw" / "sbu" / "jd.unordered")
    assert main(["evaluate", "--index", str(idx), "--matrix", mat, "--name", "jd.unordered",
                 "--classifiers", "svm_linear", "svm_rbf_dtw", "nn1", "--C-grid", "0.1", "1",
                 "10", "--sigma-grid", "0.5", "1", "2", "--out-predictions",
                 str(tmp_path / "p.parquet"), "--out-metrics", str(tmp_path / "m.json")]) == 0
    preds = pd.read_parquet(tmp_path / "p.parquet")
    from srbp.evaluate.inputs import read_matrix
    from srbp.evaluate.protocol import make_problem

    problem = make_problem(pd.read_parquet(idx), [read_matrix(mat)])
    train = np.flatnonzero(problem.folds != 1)
    test = np.flatnonzero(problem.folds == 1)
    fitted = qm.fit(problem, ["svm_linear", "svm_rbf_dtw", "nn1"], train=train,
                    C_grid=[0.1, 1, 10], sigma_grid=[0.5, 1, 2])
    reps = [qm.Representation.from_dict({"name": "jd", "features": [
        {"name": "jd", "spec": {"kind": "jd"}}]})]
    model = qm.load(qm.save(qm.build(problem, fitted, reps, "sbu", "jd.unordered",
                                     people="unordered", train=train), tmp_path / "model"))
    assert model.meta["people"] == "unordered"
    for clf in ("svm_linear", "svm_rbf_dtw", "nn1"):
        dec, pred = model.decide([problem.matrices[0][np.ix_(test, train)]], clf)
        got = pd.DataFrame({"sequence_id": [problem.ids[i] for i in test],
                            "pred": np.array(problem.classes)[pred]})
        ref = preds[(preds["classifier"] == clf) & (preds["fold"] == 1)]
        merged = ref.merge(got, on="sequence_id")
        assert len(merged) == len(test) > 0
        assert (merged["predicted_label"] == merged["pred"]).all(), clf
        if clf != "nn1":
            cols = [f"decision_{c}" for c in problem.classes]
            ref_dec = ref.set_index("sequence_id").loc[got["sequence_id"], cols].to_numpy()
            np.testing.assert_allclose(dec, ref_dec, rtol=1e-12, atol=1e-12)


def test_a_spec_whose_people_differ_from_its_matrix_is_refused(library, tmp_path, capsys):
    for people, matrix in (("unordered", "jd"), ("ordered", "jd.unordered")):
        spec = {"dataset": "sbu", "evaluation": "x", "people": people, "representations": [
            {"name": "jd", "matrix": str(library / "dtw" / "sbu" / matrix),
             "features": [{"name": "jd", "spec": {"kind": "jd"}}]}]}
        out = tmp_path / f"m-{people}"
        rc = main(["model", "--index", str(library / "index" / "sbu.parquet"),
                   "--spec", json.dumps(spec), "--out", str(out)])
        assert rc == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"but the spec's people is '{people}'" in err[0]
        assert not out.exists()


def test_unordered_query_command_writes_the_orders(library, sbu_root, tmp_path, capsys):
    other = swapped(sbu_root / CAPTURE, tmp_path / "sw" / "001")
    out = tmp_path / "a.parquet"
    assert main(["query", str(sbu_root / CAPTURE), str(other), "--library", str(library),
                 "--dataset", "sbu", "--model", "jd.unordered", "--k", "3",
                 "--out", str(out)]) == 0
    df = pd.read_parquet(out)
    a = df[df["capture"] == str(sbu_root / CAPTURE)].reset_index(drop=True)
    b = df[df["capture"] == str(other)].reset_index(drop=True)
    assert list(a["sequence_id"]) == list(b["sequence_id"])
    np.testing.assert_allclose(a["distance"], b["distance"], rtol=1e-9)
    assert (a["person_order"] != b["person_order"]).all()
    shutil.rmtree(tmp_path / "sw")
