"""Nothing is fitted on the test fold: poisoning it changes no fitted statistic or prediction."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from srbp.evaluate.classifiers import CLASSIFIERS, run_fold
from srbp.evaluate.protocol import NO_FOLD, Problem, fold_splits
from srbp.folds import TEST_FOLD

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
    for k in ("scaler_mean_of_means", "sigma", "sigma_scale", "widths"):
        if k in record:
            keep[k] = record[k]
    if "inner_cv" in record:
        keep["inner_scores"] = record["inner_cv"]["scores"]
        if len(record["inner_cv"].get("scores_by_sigma", {})) > 1:
            keep["inner_scores_by_sigma"] = record["inner_cv"]["scores_by_sigma"]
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


SIGMAS = [0.5, 1.0, 2.0]


@pytest.mark.parametrize("n_matrices", [1, 2])
@pytest.mark.parametrize("mode", ["fixed", "inner_cv"])
def test_poisoned_test_fold_does_not_change_the_sigma_choice(make_problem_from, make_clustered,
                                                             mode, n_matrices):
    """The RBF width multiplier s (and C) come from the training folds only."""
    index, D1 = make_clustered(n_groups=10, spread=1.0, seed=0)
    _, D2 = make_clustered(n_groups=10, spread=1.0, seed=7)
    index.loc[0, "fold"] = None
    problem = make_problem_from(index, *(D1, D2)[:n_matrices])
    chosen = set()
    for split in fold_splits(problem.folds):
        clean = run_fold("svm_rbf_dtw", problem, split, C=1.0, C_grid=GRID, C_select=mode,
                         sigma_grid=SIGMAS)
        for seed in (1, 2):
            dirty = run_fold("svm_rbf_dtw", poison(problem, split.test, seed), split, C=1.0,
                             C_grid=GRID, C_select=mode, sigma_grid=SIGMAS)
            assert dirty.record["sigma_scale"] == clean.record["sigma_scale"]
            assert dirty.C == clean.C
            assert _fitted(clean.record) == _fitted(dirty.record)
            np.testing.assert_array_equal(clean.predicted, dirty.predicted)
            np.testing.assert_allclose(clean.decision, dirty.decision, rtol=0, atol=1e-12)
        assert sorted(clean.record["inner_cv"]["scores_by_sigma"]) == SIGMAS
        for inner in clean.record["inner_cv"]["inner"]:
            assert not (set(inner["train"].tolist()) | set(inner["test"].tolist())) & set(
                split.test.tolist())
        chosen.add(clean.record["sigma_scale"])
    if (mode, n_matrices) == ("inner_cv", 1):
        assert len(chosen) > 1  # the choice is not constant: the test would see a leak


def test_control_poisoning_training_rows_changes_the_sigma_scores(toy):
    split = fold_splits(toy.folds)[0]
    clean = run_fold("svm_rbf_dtw", toy, split, C_grid=GRID, C_select="inner_cv",
                     sigma_grid=SIGMAS)
    dirty = run_fold("svm_rbf_dtw", poison(toy, split.train[:10]), split, C_grid=GRID,
                     C_select="inner_cv", sigma_grid=SIGMAS)
    assert (clean.record["inner_cv"]["scores_by_sigma"]
            != dirty.record["inner_cv"]["scores_by_sigma"])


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


# --- per-fold matrices (srbp dtw-folds: block weights fitted on each fold's training set) ---


def _fold_problems(tmp_path, rows, a, b, tag):
    import pandas as pd

    from srbp.dtw.foldwise import compute_fold_matrices
    from srbp.evaluate.inputs import read_matrix
    from srbp.evaluate.protocol import make_problem
    from tests.dtw.conftest import write_features
    from tests.dtw.test_foldwise import write_index

    index = write_index(tmp_path / f"index_{tag}.parquet", rows)
    fa = write_features(tmp_path / f"a_{tag}.parquet", a, "rp", "da")
    fb = write_features(tmp_path / f"b_{tag}.parquet", b, "srbp_limb", "db")
    summary = compute_fold_matrices(index, [[fa], [fb]], tmp_path / f"m_{tag}")
    df = pd.DataFrame(rows)
    probs = {int(f): make_problem(df, [read_matrix(tmp_path / f"m_{tag}" / f"fold{f}")])
             for f in summary["folds"]}
    return summary, probs


def test_per_fold_matrices_poisoned_test_fold_changes_no_fit(tmp_path):
    """Changing the test fold's features (and labels) changes neither that fold's block
    weights nor any statistic fitted for it; the other folds' weights do change."""
    from tests.dtw.test_foldwise import _poison, synthetic

    rows, a, b = synthetic(n_groups=6)
    clean_summary, clean = _fold_problems(tmp_path, rows, a, b, "clean")
    for f in (1, 3):
        victims = [r["sequence_id"] for r in rows if r["fold"] == f]
        dirty_rows = [dict(r, label=CLASSES_SHIFT[r["label"]]) if r["fold"] == f else r
                      for r in rows]
        dirty_summary, dirty = _fold_problems(tmp_path, dirty_rows, _poison(a, victims, 1),
                                              _poison(b, victims, 2), f"dirty{f}")
        assert dirty_summary["folds"][str(f)]["weights"] == \
            clean_summary["folds"][str(f)]["weights"]
        for g in set(clean_summary["folds"]) - {str(f)}:
            assert dirty_summary["folds"][g]["weights"] != clean_summary["folds"][g]["weights"]
        split = next(s for s in fold_splits(clean[f].folds) if s.fold == f)
        tr = np.ix_(split.train, split.train)
        # equal up to float rounding of the blocked BLAS frame costs (the weights are exact)
        np.testing.assert_allclose(clean[f].matrices[0][tr], dirty[f].matrices[0][tr],
                                   rtol=1e-12, atol=0)
        te = np.ix_(split.test, split.train)
        assert not np.allclose(clean[f].matrices[0][te], dirty[f].matrices[0][te])  # poisoned
        for name in CLASSIFIERS:
            c = run_fold(name, clean[f], split, C_grid=GRID, C_select="inner_cv")
            d = run_fold(name, dirty[f], split, C_grid=GRID, C_select="inner_cv")
            assert c.C == d.C
            fc, fd = _fitted(c.record), _fitted(d.record)
            assert fc.keys() == fd.keys()
            for k in fc:
                assert fd[k] == pytest.approx(fc[k], rel=1e-9), (name, k)


CLASSES_SHIFT = {"a": "b", "b": "c", "c": "a"}


def test_fold_problems_equal_to_shared_problem_give_the_shared_results(toy):
    from srbp.evaluate.classifiers import cross_validate
    from srbp.evaluate.evaluation import retrieval_per_fold
    from srbp.evaluate.retrieval import evaluate_retrieval

    folds = {sp.fold: toy for sp in fold_splits(toy.folds)}
    for name in CLASSIFIERS:
        shared = cross_validate(toy, name, C_grid=GRID, C_select="inner_cv")
        per = cross_validate(toy, name, C_grid=GRID, C_select="inner_cv", fold_problems=folds)
        assert shared.summary == per.summary
    r1, r2 = evaluate_retrieval(toy), retrieval_per_fold(folds)
    assert r1.as_dict() == r2.as_dict()
    assert r2.n_queries + r2.n_without_relevant == toy.n


def test_fold_problems_must_cover_every_fold(toy):
    from srbp.errors import ConfigError
    from srbp.evaluate.classifiers import cross_validate

    folds = {sp.fold: toy for sp in fold_splits(toy.folds)[1:]}
    with pytest.raises(ConfigError, match="no per-fold"):
        cross_validate(toy, "nn1", fold_problems=folds)


def _train_test(index):
    """The clustered index under a train/test protocol: groups 0-2 the test part (fold 0),
    the others the training part in its five inner folds."""
    index = index.copy()
    test = index["group"].isin(["g00", "g01", "g02"])
    index.loc[test, "fold"] = TEST_FOLD
    return index


def test_train_test_protocol_has_one_outer_split(make_problem_from, make_clustered):
    index, D = make_clustered(n_groups=12, seed=4)
    problem = make_problem_from(_train_test(index), D)
    (split,) = fold_splits(problem.folds)
    assert split.fold == TEST_FOLD
    assert set(problem.groups[split.test]) == {"g00", "g01", "g02"}
    assert set(problem.folds[split.train]) == {1, 2, 3, 4, 5}
    assert len(split.train) + len(split.test) == problem.n


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_poisoned_test_part_changes_nothing(make_problem_from, make_clustered, name):
    """Train/test protocol: C, widths, the scaler and the SVMs come from the training part."""
    index, D1 = make_clustered(n_groups=12, spread=1.0, seed=0)
    _, D2 = make_clustered(n_groups=12, spread=1.0, seed=7)
    problem = make_problem_from(_train_test(index), D1, D2)
    (split,) = fold_splits(problem.folds)
    clean = run_fold(name, problem, split, C=1.0, C_grid=GRID, C_select="inner_cv",
                     sigma_grid=SIGMAS)
    dirty = run_fold(name, poison(problem, split.test), split, C=1.0, C_grid=GRID,
                     C_select="inner_cv", sigma_grid=SIGMAS)
    np.testing.assert_array_equal(clean.predicted, dirty.predicted)
    np.testing.assert_allclose(clean.decision, dirty.decision, rtol=0, atol=1e-12)
    assert clean.C == dirty.C and _fitted(clean.record) == _fitted(dirty.record)
    for inner in clean.record.get("inner_cv", {}).get("inner", []):
        assert not (set(inner["train"].tolist()) | set(inner["test"].tolist())) & set(
            split.test.tolist())


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_a_model_s_unknown_statistics_see_no_test_fold(make_problem_from, make_clustered, name):
    """A model trained on a fold's training sequences: its calibration (Platt A, B by inner CV)
    and the library's nearest-neighbour distances are those of the training folds only."""
    from srbp.query import model as qm

    index, D1 = make_clustered(n_groups=10, spread=1.0, seed=0)
    _, D2 = make_clustered(n_groups=10, spread=1.0, seed=7)
    problem = make_problem_from(index, D1, D2)
    reps = [qm.Representation.from_dict({"name": f"r{m}", "features": [
        {"name": "jd", "spec": {"kind": "jd"}}]}) for m in range(2)]
    for split in fold_splits(problem.folds):
        models = []
        for p in (problem, poison(problem, split.test), poison(problem, split.test, seed=2)):
            fitted = qm.fit(p, [name], train=split.train, C_grid=GRID, sigma_grid=SIGMAS)
            models.append(qm.build(p, fitted, reps, "toy", "toy", train=split.train))
        clean = models[0]
        assert clean.fitted[name].params["calibration"]["A"][0] is not None
        for dirty in models[1:]:
            assert (dirty.fitted[name].params["calibration"]
                    == clean.fitted[name].params["calibration"])
            for a, b in zip(clean.nn_reference, dirty.nn_reference, strict=True):
                np.testing.assert_array_equal(a, b)


def test_control_poisoning_training_rows_changes_the_unknown_statistics(toy):
    from srbp.query import model as qm

    split = fold_splits(toy.folds)[0]
    reps = [qm.Representation.from_dict({"name": "r", "features": [
        {"name": "jd", "spec": {"kind": "jd"}}]})]
    built = []
    for p in (toy, poison(toy, split.train[:10])):
        fitted = qm.fit(p, ["svm_linear"], train=split.train, C_grid=GRID)
        built.append(qm.build(p, fitted, reps, "toy", "toy", train=split.train))
    assert (built[0].fitted["svm_linear"].params["calibration"]
            != built[1].fitted["svm_linear"].params["calibration"])
    assert not np.array_equal(built[0].nn_reference[0], built[1].nn_reference[0])
