"""Fold splits, alignment, training-only statistics and accuracy summaries, by hand."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from srbp.errors import ConfigError
from srbp.evaluate.protocol import (
    NO_FOLD,
    DistanceScaler,
    fold_splits,
    inner_splits,
    make_problem,
    median_offdiagonal,
    summarise_accuracy,
)


def test_fold_splits_exclude_null_fold_and_partition():
    folds = np.array([1, 2, 3, NO_FOLD, 1, 2, 3])
    splits = fold_splits(folds)
    assert [s.fold for s in splits] == [1, 2, 3]
    for s in splits:
        assert 3 not in s.train and 3 not in s.test  # index 3 has no fold
        assert not set(s.train) & set(s.test)
        assert set(folds[s.test]) == {s.fold}
        assert set(s.train) | set(s.test) == {0, 1, 2, 4, 5, 6}
    assert sorted(np.concatenate([s.test for s in splits]).tolist()) == [0, 1, 2, 4, 5, 6]


def test_fold_splits_need_two_folds():
    with pytest.raises(ConfigError):
        fold_splits(np.array([1, 1, NO_FOLD]))


def test_inner_splits_only_see_training_folds():
    folds = np.array([1, 2, 3, 4, 1, 2, 3, 4, NO_FOLD])
    outer = fold_splits(folds)[2]  # test fold 3
    inner = inner_splits(folds, outer.train)
    assert [s.fold for s in inner] == [1, 2, 4]
    for s in inner:
        assert set(s.train) | set(s.test) == set(outer.train)
        assert not set(s.test) & set(outer.test)
        assert not set(s.train) & set(outer.test)


def test_distance_scaler_by_hand():
    D = np.array([[0.0, 2.0, 4.0, 9.0],
                  [2.0, 0.0, 2.0, 9.0],
                  [4.0, 2.0, 0.0, 1.0],
                  [9.0, 9.0, 1.0, 0.0]])
    train = np.array([0, 1])
    sc = DistanceScaler.fit([D], train)
    # column 0 over rows {0,1}: [0, 2] -> mean 1, std 1; column 1: [2, 0] -> mean 1, std 1
    np.testing.assert_allclose(sc.means[0], [1.0, 1.0])
    np.testing.assert_allclose(sc.stds[0], [1.0, 1.0])
    np.testing.assert_allclose(sc.transform([D], np.array([2, 3])), [[3.0, 1.0], [8.0, 8.0]])
    # two identical training sequences: zero-std columns get std 1 (mean 0 stays)
    E = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    sc = DistanceScaler.fit([E, 2 * E], np.array([0, 1]))
    np.testing.assert_allclose(sc.stds[0], [1.0, 1.0])
    X = sc.transform([E, 2 * E], np.array([2]))
    assert X.shape == (1, 4)  # two matrices, two training columns each, concatenated
    np.testing.assert_allclose(X, [[1.0, 1.0, 2.0, 2.0]])
    np.testing.assert_array_equal(sc.fitted_on, [0, 1])


def test_median_offdiagonal_ignores_diagonal():
    D = np.array([[0.0, 1.0, 5.0], [1.0, 0.0, 3.0], [5.0, 3.0, 0.0]])
    assert median_offdiagonal(D, np.arange(3)) == 3.0
    assert median_offdiagonal(D, np.array([0, 1])) == 1.0


def test_accuracy_mean_of_folds_and_pooled():
    folds = [1, 1, 1, 2]
    true = ["a", "b", "a", "b"]
    pred = ["a", "b", "b", "b"]
    s = summarise_accuracy(folds, true, pred)
    assert s.per_fold == {1: pytest.approx(2 / 3), 2: 1.0}
    assert s.mean_of_folds == pytest.approx((2 / 3 + 1) / 2)
    assert s.pooled == pytest.approx(3 / 4)
    assert s.n_test == {1: 3, 2: 1}
    assert s.n_correct == {1: 2, 2: 1}


def test_make_problem_aligns_and_checks():
    index = pd.DataFrame({"sequence_id": ["b", "a", "c"], "label": ["y", "x", "x"],
                          "group": ["g1", "g1", "g2"], "fold": [1, 1, None], "dataset": "d"})
    ids = ["c", "a", "b"]
    D = np.array([[0.0, 1.0, 2.0], [1.0, 0.0, 3.0], [2.0, 3.0, 0.0]])
    p = make_problem(index, [(ids, D)])
    assert p.ids == ("a", "b", "c")
    np.testing.assert_array_equal(p.matrices[0], [[0, 3, 1], [3, 0, 2], [1, 2, 0]])
    assert list(p.folds) == [1, 1, NO_FOLD]
    assert p.classes == ("x", "y")
    with pytest.raises(ConfigError, match="lacks"):
        make_problem(index, [(["a", "b"], D[:2, :2])])
    bad = D.copy()
    bad[0, 1] = 7.0
    with pytest.raises(ConfigError, match="symmetric"):
        make_problem(index, [(ids, bad)])
