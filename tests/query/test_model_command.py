"""``srbp model`` on a real mini library: a model that predicts a fold as srbp evaluate does."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from srbp.cli import main
from srbp.query import model as qm


def test_model_command_writes_a_loadable_model(library, capsys):
    model = qm.load(library / "models" / "sbu" / "jd+rp")
    index = pd.read_parquet(library / "index" / "sbu.parquet")
    assert model.training_ids == sorted(index["sequence_id"])
    assert model.meta["primary"] == "svm_linear"
    assert [r.name for r in model.representations] == ["jd", "rp"]
    assert set(model.fitted) == {"svm_linear", "svm_rbf_dtw", "nn1"}


def test_model_refuses_a_spec_that_does_not_describe_the_matrix(library, tmp_path, capsys):
    spec = {"dataset": "sbu", "evaluation": "x", "representations": [
        {"name": "jd", "matrix": str(library / "dtw" / "sbu" / "jd"),
         "features": [{"name": "rp", "spec": {"kind": "rp"}}]}]}
    rc = main(["model", "--index", str(library / "index" / "sbu.parquet"),
               "--spec", json.dumps(spec), "--out", str(tmp_path / "m")])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "does not describe this matrix" in err[0]
    assert not (tmp_path / "m").exists()


def test_model_of_a_fold_matches_srbp_evaluate(library, tmp_path):
    """Trained on folds 3 and 4, the model predicts fold 1 as srbp evaluate's fold 1."""
    idx = library / "index" / "sbu.parquet"
    mat = str(library / "dtw" / "sbu" / "jd")
    assert main(["evaluate", "--index", str(idx), "--matrix", mat, "--name", "jd",
                 "--classifiers", "svm_linear", "svm_rbf_dtw", "--C-grid", "0.1", "1", "10",
                 "--sigma-grid", "0.5", "1", "2", "--out-predictions",
                 str(tmp_path / "p.parquet"), "--out-metrics", str(tmp_path / "m.json")]) == 0
    preds = pd.read_parquet(tmp_path / "p.parquet")
    from srbp.evaluate.inputs import read_matrix
    from srbp.evaluate.protocol import make_problem

    index = pd.read_parquet(idx)
    problem = make_problem(index, [read_matrix(mat)])
    train = np.flatnonzero(problem.folds != 1)
    test = np.flatnonzero(problem.folds == 1)
    fitted = qm.fit(problem, ["svm_linear", "svm_rbf_dtw"], train=train, C_grid=[0.1, 1, 10],
                   sigma_grid=[0.5, 1, 2])
    reps = [qm.Representation.from_dict({"name": "jd", "features": [
        {"name": "jd", "spec": {"kind": "jd"}}]})]
    model = qm.load(qm.save(qm.build(problem, fitted, reps, "sbu", "jd", train=train),
                          tmp_path / "model"))
    for clf in ("svm_linear", "svm_rbf_dtw"):
        dec, pred = model.decide([problem.matrices[0][np.ix_(test, train)]], clf)
        got = pd.DataFrame({"sequence_id": [problem.ids[i] for i in test],
                            "pred": np.array(problem.classes)[pred]})
        ref = preds[(preds["classifier"] == clf) & (preds["fold"] == 1)]
        merged = ref.merge(got, on="sequence_id")
        assert len(merged) == len(test)
        assert (merged["predicted_label"] == merged["pred"]).all()
        cols = [f"decision_{c}" for c in problem.classes]
        ref_dec = ref.set_index("sequence_id").loc[got["sequence_id"], cols].to_numpy()
        np.testing.assert_allclose(dec, ref_dec, rtol=1e-12, atol=1e-12)
