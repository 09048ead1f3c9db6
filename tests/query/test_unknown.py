"""Answers that say when they do not know: the library's distances, calibration, the rule."""

from __future__ import annotations

import numpy as np
import pytest

from srbp.errors import ConfigError
from srbp.query import model as qm
from srbp.query import unknown
from tests.query.model_edits import resigned
from tests.query.test_model import GRID, REPS, SIGMAS, _problem


def test_platt_fit_is_scikit_learn_s_sigmoid_calibration():
    from sklearn.calibration import _sigmoid_calibration

    rng = np.random.default_rng(3)
    f = rng.normal(size=300)
    y = (rng.uniform(size=300) < 1 / (1 + np.exp(-2.0 * f + 0.5))).astype(int)
    A, B = unknown.platt_fit(f, y)
    a, b = _sigmoid_calibration(f, y)
    assert abs(A - a) < 2e-3 and abs(B - b) < 2e-3
    assert A < 0  # larger decision value, more probable


def test_nn_reference_leaves_the_unit_out():
    D = np.array([[0, 1, 5, 7], [1, 0, 6, 2], [5, 6, 0, 3], [7, 2, 3, 0]], dtype=float)
    groups = np.array(["g1", "g1", "g2", "g3"])
    # 0: others 5, 7 -> 5; 1: 6, 2 -> 2; 2: 5, 6, 3 -> 3; 3: 7, 2, 3 -> 2
    np.testing.assert_array_equal(unknown.nn_reference(D, np.arange(4), groups), [2, 2, 3, 5])
    # only the training rows and columns: sequence 3 left out
    np.testing.assert_array_equal(unknown.nn_reference(D, np.arange(3), groups), [5, 5, 6])
    # one group: leave the sequence itself out
    np.testing.assert_array_equal(unknown.nn_reference(D, np.arange(2), groups[:2]), [1, 1])
    problem = _problem()
    name, units = unknown.leave_out(problem, np.arange(problem.n))
    assert name == "fold" and units is problem.folds
    one_fold = np.flatnonzero(problem.folds == 1)
    name, units = unknown.leave_out(problem, one_fold)
    assert name == "group" and (units == problem.groups).all()


def test_percentile_and_the_rule():
    ref = np.array([1.0, 2.0, 3.0, 4.0])
    assert [unknown.percentile(ref, d) for d in (0.0, 2.0, 2.5, 4.0, 9.0, np.inf)] == [
        0.0, 50.0, 50.0, 100.0, 100.0, 100.0]
    rule = {"max_nn_percentile": 99.0, "min_probability": 0.5}
    assert unknown.assess("a", 0.9, [50.0, 10.0], rule) == {
        "answer": "a", "inside_library": True, "why": []}
    out = unknown.assess("a", 0.9, [50.0, 100.0], rule)
    assert out["answer"] == "unknown" and not out["inside_library"]
    out = unknown.assess("a", 0.3, [50.0], rule)
    assert out["answer"] == "unknown" and out["inside_library"]
    assert out["why"] == ["not confident (probability 0.300 below 0.5)"]
    assert unknown.assess("a", None, [0.0], rule)["answer"] == "a"  # no calibration
    with pytest.raises(ConfigError, match=r"0\.\.1"):
        unknown.check_thresholds(99, 1.5)


def test_probabilities_sum_to_one_and_follow_the_decision_values():
    cal = {"A": [-2.0, -1.0, None], "B": [0.0, 0.5, None]}
    dec = np.array([[1.0, -1.0, 3.0], [-1.0, 2.0, -np.inf], [np.inf, -np.inf, 0.0]])
    p = unknown.probabilities(dec, cal)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)
    assert (p[:, 2] == 0).all()  # no calibration for class c: probability 0
    assert p[0, 0] > p[0, 1] and p[1, 1] > p[1, 0]
    np.testing.assert_allclose(p[2], [1.0, 0.0, 0.0])
    assert unknown.probabilities(dec, {}) is None


@pytest.mark.parametrize("name", ["svm_linear", "svm_rbf_dtw", "nn1"])
def test_a_saved_model_holds_the_statistics_and_is_calibrated(tmp_path, name):
    problem = _problem(2)
    fitted = qm.fit(problem, [name], C_grid=GRID, sigma_grid=SIGMAS)
    model = qm.load(qm.save(qm.build(problem, fitted, REPS * 2, "toy", "toy",
                                     max_nn_percentile=95, min_probability=0.6),
                            tmp_path / "m"))
    assert model.meta["unknown"]["max_nn_percentile"] == 95.0
    assert model.meta["unknown"]["min_probability"] == 0.6
    assert model.meta["unknown"]["nn_distance"]["leave_out"] == "fold"
    train = np.arange(problem.n)
    for m, D in enumerate(problem.matrices):
        np.testing.assert_array_equal(model.nn_reference[m],
                                      unknown.nn_reference(D, train, problem.folds))
    cal = model.fitted[name].params["calibration"]
    assert cal["n_decisions"] == problem.n and len(cal["A"]) == len(problem.classes)
    # out-of-fold probabilities of the training sequences: better than chance, Brier < prior's
    dec, rows = unknown.inner_cv_decisions(name, problem, train, fitted[name].params.get("C"),
                                           fitted[name].params.get("sigma_scale", 1.0))
    p = model.probabilities(dec, name)
    onehot = np.eye(len(problem.classes))[problem.label_codes()[rows]]
    assert ((p - onehot) ** 2).sum(axis=1).mean() < 2 / 3


def test_an_old_format_or_bad_reference_is_refused_in_one_line(tmp_path):
    problem = _problem()
    fitted = qm.fit(problem, ["svm_linear"], C_grid=GRID)
    path = qm.save(qm.build(problem, fitted, REPS, "toy", "toy"), tmp_path / "m")
    ref = np.load(path / "arrays" / "library.nn_distance_0.npy")
    resigned(path, arrays={"library.nn_distance_0.npy": ref[::-1].copy()})
    with pytest.raises(qm.ModelError, match="not sorted ascending") as exc:
        qm.load(path)
    assert "\n" not in str(exc.value)
    resigned(path, lambda m: m.update(format="srbp-model/1"))
    with pytest.raises(qm.ModelError, match=r"model format srbp-model/1 .*retrain the model"):
        qm.load(path)
    resigned(path, lambda m: m.update(format=qm.FORMAT, unknown={"max_nn_percentile": 120,
                                                                 "min_probability": 0.5}))
    with pytest.raises(qm.ModelError, match=r"0\.\.100"):
        qm.load(path)
