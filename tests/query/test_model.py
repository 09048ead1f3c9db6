"""Persisted models: same classifier as the cross-validation, refused when edited."""

from __future__ import annotations

import json

import numpy as np
import pytest

from srbp.evaluate.classifiers import cross_validate
from srbp.evaluate.protocol import fold_splits
from srbp.query import model as qm
from tests.evaluate.conftest import as_problem, clustered
from tests.query.model_edits import resigned as _resigned

REPS = [qm.Representation.from_dict({"name": "toy", "features": [{"name": "jd",
                                                                 "spec": {"kind": "jd"}}]})]
GRID = [0.01, 0.1, 1, 10, 100]
SIGMAS = [0.5, 1, 2]


def _problem(n_matrices: int = 1, seed: int = 0):
    index, D = clustered(n_groups=10, spread=1.0, seed=seed)
    mats = [D]
    for k in range(1, n_matrices):
        mats.append(clustered(n_groups=10, spread=0.7, seed=seed + 10 * k)[1])
    return as_problem(index, *mats)


@pytest.mark.parametrize("n_matrices", [1, 2])
@pytest.mark.parametrize("name", ["svm_linear", "svm_rbf_dtw", "nn1"])
def test_model_predicts_a_fold_as_the_cross_validation(tmp_path, name, n_matrices):
    problem = _problem(n_matrices)
    cv = cross_validate(problem, name, C_grid=GRID, C_select="inner_cv", sigma_grid=SIGMAS)
    reps = REPS * n_matrices
    for sp, fr in zip(fold_splits(problem.folds), cv.folds, strict=True):
        fitted = qm.fit(problem, [name], train=sp.train, C_grid=GRID, sigma_grid=SIGMAS)
        model = qm.build(problem, fitted, reps, "toy", "toy", train=sp.train)
        model = qm.load(qm.save(model, tmp_path / f"m{sp.fold}"))  # through the files
        blocks = [D[np.ix_(sp.test, sp.train)] for D in problem.matrices]
        dec, pred = model.decide(blocks)
        assert np.array_equal(pred, fr.predicted)
        np.testing.assert_allclose(dec, fr.decision, rtol=1e-12, atol=1e-12)
        assert model.fitted[name].params["C"] == fr.C
        assert model.training_ids == [problem.ids[i] for i in sp.train]


def _saved(tmp_path):
    problem = _problem()
    fitted = qm.fit(problem, ["svm_linear", "svm_rbf_dtw"], C_grid=GRID, sigma_grid=SIGMAS)
    return qm.save(qm.build(problem, fitted, REPS, "toy", "toy"), tmp_path / "model")


def test_hand_edited_model_json_is_refused(tmp_path):
    path = _saved(tmp_path)
    meta = json.loads((path / "model.json").read_text())
    meta["classifiers"]["svm_linear"]["C"] = 1234.0
    (path / "model.json").write_text(json.dumps(meta))
    with pytest.raises(qm.ModelError, match="model_digest"):
        qm.load(path)


def test_changed_array_digest_or_truncated_array_is_refused(tmp_path):
    path = _saved(tmp_path)
    arr = sorted((path / "arrays").glob("svm_linear.xtr.npy"))[0]
    arr.write_bytes(arr.read_bytes()[:-8])
    with pytest.raises(qm.ModelError, match="truncated"):
        qm.load(path)
    path = _saved(tmp_path)
    meta = json.loads((path / "model.json").read_text())
    name = next(iter(meta["arrays"]))
    meta["arrays"][name]["sha256"] = "0" * 64
    (path / "model.json").write_text(json.dumps(meta))
    with pytest.raises(qm.ModelError):
        qm.load(path)


def test_other_code_or_features_are_refused(tmp_path, monkeypatch):
    path = _saved(tmp_path)
    monkeypatch.setattr(qm, "classifier_code_digest", lambda: "0123456789abcdef")
    with pytest.raises(qm.ModelError, match="other classifier code"):
        qm.load(path)
    monkeypatch.undo()
    model = qm.load(path)
    with pytest.raises(qm.ModelError, match="digest"):
        qm.check_library(model, {"jd": {"params_digest": "ffffffffffffffff"}})
    from srbp.features import featuresets

    monkeypatch.setitem(featuresets.CODE_VERSION, "jd", "2")
    with pytest.raises(qm.ModelError, match="installed feature code"):
        qm.load(path)


def test_nothing_pickled(tmp_path):
    path = _saved(tmp_path)
    for f in (path / "arrays").iterdir():
        a = np.load(f, allow_pickle=False)
        assert a.dtype != object


def test_non_finite_parameters_are_written_as_null_and_read_as_none(tmp_path):
    problem = _problem()
    fitted = qm.fit(problem, ["nn1"])
    fitted["nn1"].params["inner_cv_mean_accuracy"] = {"1.0": float("nan")}
    fitted["nn1"].params["C"] = float("inf")
    path = qm.save(qm.build(problem, fitted, REPS, "toy", "toy"), tmp_path / "model")
    text = (path / "model.json").read_text()
    assert "NaN" not in text and "Infinity" not in text and '"nan"' not in text
    params = qm.load(path).fitted["nn1"].params
    assert params["C"] is None and params["inner_cv_mean_accuracy"] == {"1.0": None}


def _arr(path, fname):
    return np.load(path / "arrays" / fname, allow_pickle=False)


def _set_array_name(meta, name):
    meta["classifiers"]["svm_linear"]["arrays"]["xtr"] = name
    meta["arrays"][name] = meta["arrays"]["svm_linear.xtr.npy"]


@pytest.mark.parametrize(("case", "expect"), [
    ("no-code", r"malformed model \(KeyError: missing key 'code'\)"),
    ("nan-intercept", r"classifier svm_linear: intercepts: holds NaN"),
    ("xtr-shape", r"classifier svm_linear: xtr: shape \(60, 59\) dtype float64, "
                  r"expected \(60, 60\)"),
    ("support-outside", r"classifier svm_rbf_dtw: support_0 outside 0\.\.59"),
    ("nan-mean", r"classifier svm_linear: mean_0: holds non-finite"),
    ("widths", r"classifier svm_rbf_dtw: widths \[1\.0, 2\.0\], expected 1"),
    ("primary", r"primary classifier 'nn1' not stored"),
    ("name-parent", r"array name '\.\./\.\.' is not a plain file name"),
    ("name-absolute", r"array name '/etc/passwd' is not a plain file name"),
    ("name-dotdot", r"array name '\.\.' is not a plain file name"),
])
def test_a_resigned_edited_model_is_one_line(tmp_path, case, expect):
    """An edited model whose digests were recomputed: a one-line ModelError at load (naming
    model.json), never IndexError / KeyError / a matmul mismatch, nor NaN decisions."""
    path = _saved(tmp_path)
    edits = {
        "no-code": lambda m: m.pop("code"),
        "widths": lambda m: m["classifiers"]["svm_rbf_dtw"].update(widths=[1.0, 2.0]),
        "primary": lambda m: m.update(primary="nn1"),
        "name-parent": lambda m: _set_array_name(m, "../.."),
        "name-absolute": lambda m: _set_array_name(m, "/etc/passwd"),
        "name-dotdot": lambda m: _set_array_name(m, ".."),
    }
    arrays = {
        "nan-intercept": {"svm_linear.intercepts.npy":
                          _arr(path, "svm_linear.intercepts.npy") * np.nan},
        "xtr-shape": {"svm_linear.xtr.npy": _arr(path, "svm_linear.xtr.npy")[:, :-1]},
        "support-outside": {"svm_rbf_dtw.support_0.npy":
                            _arr(path, "svm_rbf_dtw.support_0.npy") + 1000},
        "nan-mean": {"svm_linear.mean_0.npy": _arr(path, "svm_linear.mean_0.npy") * np.nan},
    }
    _resigned(path, edits.get(case), arrays.get(case))
    with pytest.raises(qm.ModelError, match=expect) as err:
        qm.load(path)
    assert "\n" not in str(err.value) and str(err.value).startswith(str(path))


def test_save_of_a_loaded_model_is_loaded_and_identical(tmp_path):
    """``save(load(p), q)`` writes a model ``load`` accepts, file for file the same as ``p``."""
    path = _saved(tmp_path)
    again = qm.save(qm.load(path), tmp_path / "again")
    model = qm.load(again)
    assert (again / "model.json").read_bytes() == (path / "model.json").read_bytes()
    for f in (path / "arrays").iterdir():
        assert (again / "arrays" / f.name).read_bytes() == f.read_bytes()
    assert model.meta == qm.load(path).meta


_RETRAIN = """
import sys
from pathlib import Path
from srbp.query import model as qm
a, b, target, n = qm.load(sys.argv[1]), qm.load(sys.argv[2]), Path(sys.argv[3]), int(sys.argv[4])
for k in range(n):
    qm.save(a if k % 2 else b, target)
"""


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_a_model_read_while_it_is_retrained_is_the_old_or_the_new(tmp_path):
    """A process saving two models in turn over one folder (the models retrained, 200 times)
    while this one loads it: every load gives one of the two models, whole, never "no such
    model" nor a mixture; no hidden older copy is left."""
    import subprocess
    import sys

    problem = _problem()
    models = {}
    for C in (1.0, 10.0):
        fitted = qm.fit(problem, ["svm_linear", "nn1"], C=C)
        models[C] = qm.save(qm.build(problem, fitted, REPS, "toy", "toy"), tmp_path / f"C{C}")
    digests = {qm.load(p).meta["model_digest"] for p in models.values()}
    target = tmp_path / "models" / "toy"
    qm.save(qm.load(models[1.0]), target)
    writer = subprocess.Popen([sys.executable, "-c", _RETRAIN, *map(str, models.values()),
                               str(target), "200"], stderr=subprocess.PIPE, text=True)
    loads = 0
    while writer.poll() is None:
        assert qm.load(target).meta["model_digest"] in digests
        loads += 1
    assert writer.returncode == 0, writer.stderr.read()[-2000:]
    assert loads > 0
    assert sorted(p.name for p in target.parent.iterdir()) == ["toy"]
