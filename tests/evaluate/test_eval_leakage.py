"""Nothing is fitted on the test fold: poisoning it changes no fitted statistic or prediction."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from srbp.evaluate.classifiers import CLASSIFIERS, run_fold
from srbp.evaluate.protocol import NO_FOLD, Problem, fold_splits

GRID = [0.01, 0.1, 1.0, 10.0]


def poison(problem: Problem, victims: np.ndarray, seed: int = 1) -> Problem:
    """Random distances among ``victims`` (symmetric, every matrix) and shifted labels."""
    rng = np.random.default_rng(seed)
    mats = []
    for D in problem.matrices:
        P = D.copy()
        noise = rng.uniform(0.0, 50.0, size=(len(victims), len(victims)))
        noise = noise + noise.T
        np.fill_diagonal(noise, 0.0)
        P[np.ix_(victims, victims)] = noise
        mats.append(P)
    labels = problem.labels.copy()
    cls = list(problem.classes)
    labels[victims] = [cls[(cls.index(lab) + 1) % len(cls)] for lab in labels[victims]]
    return replace(problem, matrices=tuple(mats), labels=labels)


def _fitted(record: dict) -> dict:
    """The statistics a fold fitted (not the index sets)."""
    keep = {}
    for k in ("scaler_mean_of_means", "sigma", "widths"):
        if k in record:
            keep[k] = record[k]
    if "inner_cv" in record:
        keep["inner_scores"] = record["inner_cv"]["scores"]
    return keep


@pytest.mark.parametrize("name", CLASSIFIERS)
@pytest.mark.parametrize("mode", ["fixed", "inner_cv"])
def test_poisoned_test_fold_changes_nothing(make_problem_from, make_clustered, name, mode):
    index, D1 = make_clustered(n_groups=10, spread=1.0, seed=0)
    _, D2 = make_clustered(n_groups=10, spread=1.0, seed=7)
    index.loc[0, "fold"] = None
    problem = make_problem_from(index, D1, D2)  # a joined representation of two matrices
    for split in fold_splits(problem.folds):
        clean = run_fold(name, problem, split, C=1.0, C_grid=GRID, C_select=mode)
        dirty = run_fold(name, poison(problem, split.test), split, C=1.0, C_grid=GRID,
                         C_select=mode)
        np.testing.assert_array_equal(clean.predicted, dirty.predicted)
        np.testing.assert_allclose(clean.decision, dirty.decision, rtol=0, atol=1e-12)
        assert clean.C == dirty.C
        assert _fitted(clean.record) == _fitted(dirty.record)


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_sequences_without_fold_are_never_used(make_problem_from, make_clustered, name):
    index, D = make_clustered(n_groups=10, seed=3)
    index.loc[[0, 5, 11], "fold"] = None
    problem = make_problem_from(index, D)
    unfolded = np.flatnonzero(problem.folds == NO_FOLD)
    assert len(unfolded) == 3
    for split in fold_splits(problem.folds):
        assert not set(unfolded) & (set(split.train) | set(split.test))
        clean = run_fold(name, problem, split, C_grid=GRID, C_select="inner_cv")
        dirty = run_fold(name, poison(problem, unfolded), split, C_grid=GRID,
                         C_select="inner_cv")
        np.testing.assert_array_equal(clean.predicted, dirty.predicted)
        np.testing.assert_allclose(clean.decision, dirty.decision, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_records_show_fits_saw_training_only(toy, name):
    for split in fold_splits(toy.folds):
        fr = run_fold(name, toy, split, C_grid=GRID, C_select="inner_cv")
        test = set(split.test.tolist())
        seen_keys = [k for k in fr.record if k.endswith("fitted_on")]
        assert seen_keys, "every classifier records what it was fitted on"
        for k in seen_keys:
            assert set(fr.record[k].tolist()) == set(split.train.tolist()), k
        for inner in fr.record.get("inner_cv", {}).get("inner", []):
            assert not (set(inner["train"].tolist()) | set(inner["test"].tolist())) & test
            for k, v in inner["record"].items():
                if k.endswith("fitted_on"):
                    assert set(v.tolist()) == set(inner["train"].tolist())


def test_control_poisoning_training_rows_is_detected(toy):
    """The check above is sensitive: poisoning training sequences does change the fit."""
    split = fold_splits(toy.folds)[0]
    victims = split.train[:10]
    for name in ("svm_linear", "svm_rbf_dtw"):
        clean = run_fold(name, toy, split)
        dirty = run_fold(name, poison(toy, victims), split)
        assert _fitted(clean.record) != _fitted(dirty.record)
        assert not np.allclose(clean.decision, dirty.decision)
