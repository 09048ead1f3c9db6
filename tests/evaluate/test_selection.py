"""Nested selection: the choice per fold follows the inner-CV scores, never the test folds."""

from __future__ import annotations

import pytest

from srbp.errors import ConfigError
from srbp.evaluate.selection import SELECTED, select


def _metrics(rep: str, test: dict[str, float], inner: dict[str, float]) -> dict:
    return {
        "representation": rep,
        "dataset": "toy",
        "classifiers": {
            "svm_linear": {
                "accuracy_per_fold": test,
                "n_test_per_fold": {f: 10 for f in test},
                "n_correct_per_fold": {f: round(10 * a) for f, a in test.items()},
                "inner_cv_mean_accuracy": {f: {"0.1": s - 0.05, "1.0": s} for f, s in
                                           inner.items()},
            },
            "nn1": {"accuracy_per_fold": test, "n_test_per_fold": {f: 10 for f in test},
                    "n_correct_per_fold": {f: 0 for f in test}},
        },
    }


def test_choice_follows_inner_scores_not_test_accuracy() -> None:
    a = _metrics("a", {"1": 0.9, "2": 0.5}, {"1": 0.8, "2": 0.9})
    b = _metrics("b", {"1": 0.6, "2": 1.0}, {"1": 0.7, "2": 0.95})
    out = select([a, b])["classifiers"][SELECTED]
    assert out["choice_per_fold"] == {"1": "a/svm_linear", "2": "b/svm_linear"}
    assert out["accuracy_per_fold"] == {"1": 0.9, "2": 1.0}
    assert out["accuracy_mean_of_folds"] == pytest.approx(0.95)
    assert out["accuracy_pooled"] == pytest.approx(19 / 20)
    # changing test accuracies does not change any choice
    b2 = _metrics("b", {"1": 1.0, "2": 0.0}, {"1": 0.7, "2": 0.95})
    assert select([a, b2])["classifiers"][SELECTED]["choice_per_fold"] == out["choice_per_fold"]


def test_ties_go_to_the_first_name_and_nn1_is_not_a_candidate() -> None:
    a = _metrics("a", {"1": 0.1}, {"1": 0.8})
    b = _metrics("b", {"1": 0.9}, {"1": 0.8})
    res = select([b, a])
    assert res["classifiers"][SELECTED]["choice_per_fold"] == {"1": "a/svm_linear"}
    assert res["candidates"] == ["a/svm_linear", "b/svm_linear"]


def test_one_dataset_only() -> None:
    a = _metrics("a", {"1": 0.1}, {"1": 0.8})
    b = {**_metrics("b", {"1": 0.9}, {"1": 0.8}), "dataset": "other"}
    with pytest.raises(ConfigError, match="one dataset"):
        select([a, b])


def test_preregistered_classifiers_restrict_the_candidates() -> None:
    a = _metrics("a.unordered", {"1": 0.9}, {"1": 0.8})
    b = _metrics("b.unordered", {"1": 0.6}, {"1": 0.7})
    rbf = dict(a["classifiers"]["svm_linear"])
    rbf["inner_cv_mean_accuracy"] = {"1": {"1.0": 0.99}}
    rbf["accuracy_per_fold"] = {"1": 0.2}
    a["classifiers"]["svm_rbf_dtw"] = rbf
    for m in (a, b):
        m["people"] = "unordered"
    assert select([a, b])["classifiers"][SELECTED]["choice_per_fold"] == {
        "1": "a.unordered/svm_rbf_dtw"}
    res = select([a, b], ["svm_linear"])
    assert res["candidates"] == ["a.unordered/svm_linear", "b.unordered/svm_linear"]
    assert res["classifiers"][SELECTED]["accuracy_per_fold"] == {"1": 0.9}
    assert res["people"] == "unordered" and res["representation"] == "selected"
    assert select([a, b], name="pre")["representation"] == "pre"
    assert "people" not in select([a, _metrics("c", {"1": 0.5}, {"1": 0.5})])
    with pytest.raises(ConfigError, match=r"b\.unordered/svm_rbf_dtw"):
        select([a, b], ["svm_linear", "svm_rbf_dtw"])
