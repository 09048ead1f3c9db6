"""Average precision, precision at k and the retrieval protocol, against hand-worked cases."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from srbp.evaluate.protocol import make_problem
from srbp.evaluate.retrieval import (
    average_precision,
    evaluate_retrieval,
    precision_at_k,
    rank_candidates,
)


def test_average_precision_by_hand():
    assert average_precision([1, 0, 1, 0, 0]) == pytest.approx((1 / 1 + 2 / 3) / 2)
    assert average_precision([0, 1, 1]) == pytest.approx((1 / 2 + 2 / 3) / 2)
    assert average_precision([1, 1, 1]) == 1.0
    assert average_precision([0, 0, 0, 1]) == pytest.approx(1 / 4)
    assert math.isnan(average_precision([0, 0]))


def test_precision_at_k_by_hand():
    rel = [1, 0, 1, 0, 0]
    assert precision_at_k(rel, 1) == 1.0
    assert precision_at_k(rel, 2) == 0.5
    assert precision_at_k(rel, 5) == pytest.approx(0.4)
    assert precision_at_k(rel, 10) == pytest.approx(0.2)  # divided by k, not by 5
    with pytest.raises(ValueError):
        precision_at_k(rel, 0)


def test_ranking_ties_by_id():
    order = rank_candidates(np.array([1.0, 0.5, 1.0, 0.5]), ["d", "c", "a", "b"])
    assert order.tolist() == [3, 1, 2, 0]  # b, c (0.5), then a, d (1.0)


def _problem():
    # q1 and q2 share group G1 and label x and are at distance 0: q2 must never retrieve q1.
    ids = ["q1", "q2", "r1", "r2", "r3"]
    index = pd.DataFrame({"sequence_id": ids, "label": ["x", "x", "x", "y", "y"],
                          "group": ["G1", "G1", "G2", "G2", "G3"], "fold": [1, 1, 2, 2, 3]})
    D = np.array([
        [0.0, 0.0, 3.0, 1.0, 2.0],
        [0.0, 0.0, 1.0, 2.0, 3.0],
        [3.0, 1.0, 0.0, 1.0, 1.0],
        [1.0, 2.0, 1.0, 0.0, 4.0],
        [2.0, 3.0, 1.0, 4.0, 0.0],
    ])
    return make_problem(index, [(ids, D)])


def test_retrieval_excludes_own_group_and_matches_hand_values():
    res = evaluate_retrieval(_problem(), ks=(1, 2))
    t = res.per_query.set_index("sequence_id")
    # q1: candidates r1 (3, x), r2 (1, y), r3 (2, y) -> ranked r2, r3, r1 -> rel 0,0,1
    assert t.loc["q1", "n_candidates"] == 3
    assert t.loc["q1", "top1"] == "r2"
    assert t.loc["q1", "ap"] == pytest.approx(1 / 3)
    # q2: r1 (1, x), r2 (2), r3 (3) -> rel 1,0,0 -> AP 1; its twin q1 (distance 0) is excluded
    assert t.loc["q2", "top1"] == "r1"
    assert t.loc["q2", "ap"] == 1.0
    # r1 (group G2, excludes r2): q1 (3, x), q2 (1, x), r3 (1, y) -> q2, r3 (tie, by id), q1
    assert t.loc["r1", "top1"] == "q2"
    assert t.loc["r1", "ap"] == pytest.approx((1 + 2 / 3) / 2)
    # r2 (y): candidates q1, q2, r3 (4, y) -> rel 0,0,1 ; r3 (y): q1, q2, r1, r2 (4) -> last
    assert t.loc["r2", "ap"] == pytest.approx(1 / 3)
    assert t.loc["r3", "ap"] == pytest.approx(1 / 4)
    assert t.loc["r3", "n_candidates"] == 4
    assert all(t.loc[row["top1"], "group"] != row["group"] for _, row in t.iterrows())
    expected_map = np.mean([1 / 3, 1.0, (1 + 2 / 3) / 2, 1 / 3, 1 / 4])
    assert res.mean_ap == pytest.approx(expected_map)
    assert res.precision[1] == pytest.approx(np.mean([0, 1, 1, 0, 0]))
    assert res.precision[2] == pytest.approx(np.mean([0, 0.5, 0.5, 0, 0]))
    assert res.n_queries == 5 and res.n_without_relevant == 0


def test_train_test_protocol_queries_the_training_part_only():
    """Fold 0 = the test part (srbp.folds): q1 and q2 query r1, r2, r3; no one else queries."""
    problem = _problem()
    problem = type(problem)(**{**problem.__dict__, "folds": np.array([0, 0, 1, 2, 3])})
    t = evaluate_retrieval(problem, ks=(1,)).per_query.set_index("sequence_id")
    assert list(t.index) == ["q1", "q2"]
    assert t.loc["q1", "n_candidates"] == 3 and t.loc["q2", "n_candidates"] == 3
    assert t.loc["q1", "top1"] == "r2" and t.loc["q2", "top1"] == "r1"
    assert t.loc["q1", "ap"] == pytest.approx(1 / 3) and t.loc["q2", "ap"] == 1.0


def test_query_without_relevant_candidate_is_left_out_of_means():
    ids = ["a", "b", "c"]
    index = pd.DataFrame({"sequence_id": ids, "label": ["x", "x", "z"],
                          "group": ["G1", "G1", "G2"], "fold": [1, 2, 3]})
    D = np.array([[0.0, 1.0, 2.0], [1.0, 0.0, 2.0], [2.0, 2.0, 0.0]])
    res = evaluate_retrieval(make_problem(index, [(ids, D)]))
    # a and b only see c (other label); c sees a and b (other label) -> nobody has a relevant
    assert res.n_without_relevant == 3 and res.n_queries == 0
    assert math.isnan(res.mean_ap)
    d = res.as_dict()
    assert set(d) >= {"mAP", "P@1", "P@5", "P@10", "n_queries"}
