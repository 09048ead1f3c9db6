"""Model specs from the configuration, and the nested selection's winner."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from srbp.errors import ConfigError
from srbp.query.specs import model_spec, persistable, selection_spec
from srbp.query.training import winner

CONFIG = yaml.safe_load((Path(__file__).resolve().parents[2] / "config" / "config.yaml")
                        .read_text())


def test_spec_of_a_combination_and_a_window_point():
    s = model_spec(CONFIG, "results", "sbu", "jd+srbp_paper_log")
    assert [r["name"] for r in s["representations"]] == ["jd", "srbp_paper_log"]
    log = s["representations"][1]
    assert log["transforms"] == ["none", "log1p"]
    assert log["matrix"] == "results/dtw/sbu/srbp_paper_log"
    assert log["features"][1]["spec"]["kind"] == "srbp" and s["people"] == "ordered"
    w = model_spec(CONFIG, "results", "sbu", "jd.w3")
    assert w["representations"][0]["window"] == 3
    assert w["representations"][0]["matrix"] == "results/dtw/sbu/jd.w3"


def test_per_fold_weights_and_unknown_evaluations_are_not_persistable():
    assert not persistable(CONFIG, "jd+srbp_paper_trainweighted")
    assert not persistable(CONFIG, "srbp_paper_3cm")
    with pytest.raises(ConfigError, match="per fold"):
        model_spec(CONFIG, "results", "sbu", "srbp_paper_trainweighted")
    s = selection_spec(CONFIG, "results", "sbu", ["jd", "jd+srbp_paper_trainweighted"])
    assert list(s["candidates"]) == ["jd"]


def _selected(choice):
    return {"classifiers": {"selected_by_inner_cv": {
        "choice_per_fold": choice, "inner_score_per_fold": {f: 0.9 for f in choice}}}}


def test_winner_is_the_most_chosen_persistable_candidate():
    sel = _selected({"1": "jd+jd_vel/svm_rbf_dtw", "2": "jd+jd_vel/svm_rbf_dtw",
                     "3": "jd/svm_linear", "4": "jd+srbp_paper_trainweighted/svm_rbf_dtw",
                     "5": "jd+srbp_paper_trainweighted/svm_rbf_dtw"})
    ev, clf, why = winner(sel)
    assert (ev, clf) == ("jd+jd_vel", "svm_rbf_dtw")  # tie on count: name order
    ev, clf, why = winner(sel, {"jd", "jd+jd_vel"})
    assert (ev, clf) == ("jd+jd_vel", "svm_rbf_dtw") and "overall_winner_not_persistable" not in why
    ev, clf, why = winner(sel, {"jd"})
    assert ev == "jd" and why["overall_winner_not_persistable"] == "jd+jd_vel/svm_rbf_dtw"
