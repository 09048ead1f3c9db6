"""One-vs-all SVMs, 1-NN tie breaking, RBF width, inner-CV choice of C, end-to-end CV."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.svm import SVC

from srbp.errors import ConfigError
from srbp.evaluate.classifiers import (
    CLASSIFIERS,
    OneVsAllSVC,
    best_of,
    check_sigma_grid,
    cross_validate,
    decide,
    prepare,
    run_fold,
    select_params,
)
from srbp.evaluate.protocol import DistanceScaler, Split, fold_splits, make_problem


def test_one_vs_all_is_one_binary_svc_per_class_and_argmax():
    rng = np.random.default_rng(0)
    X = np.vstack([rng.normal(size=(8, 2)) + off for off in ([0, 0], [4, 0], [0, 4])])
    y = np.repeat([0, 1, 2], 8)
    model = OneVsAllSVC(3, kernel="linear", C=0.5).fit(X, y)
    dec = model.decision_function(X)
    assert dec.shape == (24, 3)
    for k in range(3):
        ref = SVC(kernel="linear", C=0.5).fit(X, (y == k).astype(int)).decision_function(X)
        np.testing.assert_allclose(dec[:, k], ref)
    np.testing.assert_array_equal(model.predict(X), np.argmax(dec, axis=1))
    assert (model.predict(X) == y).mean() > 0.9


def test_argmax_ties_go_to_first_class_and_missing_class_never_wins():
    model = OneVsAllSVC(3)
    model.models = [0.25, 0.25, -1.0]  # constant decisions stand in for fitted SVMs
    assert model.predict(np.zeros((2, 1))).tolist() == [0, 0]
    X = np.array([[0.0], [1.0], [2.0], [3.0]])
    m = OneVsAllSVC(3).fit(X, np.array([0, 0, 1, 1]))  # class 2 has no training example
    assert np.all(m.decision_function(X)[:, 2] == -np.inf)
    assert set(m.predict(X).tolist()) <= {0, 1}


def _two_train_one_test(d_b: float, d_a: float):
    """Test sequence 't' at distance d_a from train 'a' (class y) and d_b from 'b' (class x)."""
    import pandas as pd

    index = pd.DataFrame({"sequence_id": ["a", "b", "t"], "label": ["y", "x", "x"],
                          "group": ["g1", "g2", "g3"], "fold": [1, 2, 3], "dataset": "d"})
    D = np.array([[0.0, 5.0, d_a], [5.0, 0.0, d_b], [d_a, d_b, 0.0]])
    return make_problem(index, [(["a", "b", "t"], D)])


def test_nn1_ties_by_sequence_id_and_decisions():
    p = _two_train_one_test(d_b=2.0, d_a=2.0)  # equidistant: 'a' (smaller id) wins
    split = Split(fold=3, train=np.array([0, 1]), test=np.array([2]))
    fr = run_fold("nn1", p, split)
    assert p.classes[fr.predicted[0]] == "y"
    np.testing.assert_allclose(fr.decision, [[-2.0, -2.0]])  # columns x, y
    p = _two_train_one_test(d_b=1.0, d_a=2.0)
    fr = run_fold("nn1", p, split)
    assert p.classes[fr.predicted[0]] == "x"
    np.testing.assert_allclose(fr.decision, [[-1.0, -2.0]])
    assert fr.C is None


def test_svm_linear_features_are_train_standardised_distances(toy):
    split = fold_splits(toy.folds)[1]
    prep = prepare("svm_linear", toy.matrices, split)
    D = toy.matrices[0]
    block = D[np.ix_(split.train, split.train)]
    mu, sd = block.mean(0), block.std(0)
    np.testing.assert_allclose(prep.Xtr, (block - mu) / sd)
    np.testing.assert_allclose(prep.test_features(),
                               (D[np.ix_(split.test, split.train)] - mu) / sd)
    sc = DistanceScaler.fit(toy.matrices, split.train)
    np.testing.assert_allclose(sc.means[0], mu)


def test_rbf_sigma_is_median_training_distance(toy):
    split = fold_splits(toy.folds)[0]
    prep = prepare("svm_rbf_dtw", toy.matrices, split)
    block = toy.matrices[0][np.ix_(split.train, split.train)]
    sigma = np.median(block[np.triu_indices(len(split.train), 1)])
    assert prep.record["sigma"] == [pytest.approx(sigma)]
    np.testing.assert_allclose(prep.Xtr, np.exp(-(block / sigma) ** 2))
    np.testing.assert_allclose(np.diag(prep.Xtr), 1.0)


def test_select_c_uses_training_folds_only_and_is_reproducible(toy):
    split = fold_splits(toy.folds)[2]
    grid = [10.0, 0.001, 1.0]
    C, s, rec = select_params("svm_linear", toy, split.train, grid)
    assert s is None
    assert C in grid
    assert sorted(rec["scores"]) == sorted(grid)
    assert sorted(f["fold"] for f in rec["inner"]) == sorted(
        set(toy.folds[split.train].tolist()))
    for f in rec["inner"]:
        assert not set(f["test"].tolist()) & set(split.test.tolist())
    best = max(rec["scores"].values())
    assert rec["scores"][C] == best
    assert min(c for c, s in rec["scores"].items() if s == best) == C
    # the inner accuracy of each C is recomputable by hand from the inner splits
    codes = toy.label_codes()
    f0 = rec["inner"][0]
    prep = prepare("svm_linear", toy.matrices, Split(f0["fold"], f0["train"], f0["test"]))
    _, pred = decide(prep, codes, len(toy.classes), 1.0)
    assert rec["per_fold"][1.0][f0["fold"]] == pytest.approx(np.mean(pred == codes[f0["test"]]))
    with pytest.raises(ConfigError):
        select_params("svm_linear", toy, split.train, [])


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_cross_validate_separable_clusters_are_perfect(make_clustered, make_problem_from, name):
    index, D = make_clustered(n_groups=5, spread=20.0, seed=2)
    res = cross_validate(make_problem_from(index, D), name, C=1.0)
    assert res.summary.mean_of_folds == 1.0
    assert res.summary.pooled == 1.0
    assert sorted(res.summary.per_fold) == [1, 2, 3, 4, 5]


def test_cross_validate_hard_problem_is_between_chance_and_perfect(toy):
    res = cross_validate(toy, "svm_linear", C_grid=[0.01, 1.0], C_select="inner_cv")
    assert 1 / 3 < res.summary.mean_of_folds < 1.0
    assert res.parameters == {"classifier": "svm_linear", "C_select": "inner_cv",
                              "C_grid": [0.01, 1.0]}
    assert all(f.C in (0.01, 1.0) for f in res.folds)
    tested = res.tested()
    assert len(tested) == len(set(tested.tolist())) == toy.n - 1  # one sequence has no fold


def test_unknown_classifier_is_a_config_error(toy):
    with pytest.raises(ConfigError):
        cross_validate(toy, "svm_poly")


def test_ascending_c_grid_reuses_unbounded_svms_with_identical_decisions():
    rng = np.random.default_rng(3)
    X = np.vstack([rng.normal(size=(10, 6)) + 3 * off for off in np.eye(6)[:4]])
    y = np.repeat([0, 1, 2, 3], 10)
    Xte = rng.normal(size=(15, 6)) * 2
    previous = None
    reused = 0
    for C in (0.01, 0.1, 1.0, 10.0, 100.0):
        chained = OneVsAllSVC(4, C=C).fit(X, y, previous=previous)
        fresh = OneVsAllSVC(4, C=C).fit(X, y)
        assert fresh.reused == 0
        np.testing.assert_allclose(chained.decision_function(Xte), fresh.decision_function(Xte),
                                   rtol=1e-6, atol=1e-6)
        for m in chained.models:  # a kept SVM never had a dual coefficient at its bound
            assert np.abs(m.dual_coef).max() <= C
        reused += chained.reused
        previous = chained
    assert reused > 0  # separable data: the larger Cs take over the hard-margin solutions


def test_a_larger_previous_c_is_never_reused():
    rng = np.random.default_rng(4)
    X = rng.normal(size=(30, 3))
    y = rng.integers(0, 3, 30)
    big = OneVsAllSVC(3, C=10.0).fit(X, y)
    small = OneVsAllSVC(3, C=0.1).fit(X, y, previous=big)
    assert small.reused == 0


# --- svm_rbf_dtw kernel width multiplier s, chosen by inner CV (sigma_m = s * median) ---

SIGMAS = [0.5, 1.0, 2.0]


def test_rbf_sigma_scale_multiplies_the_median(toy):
    split = fold_splits(toy.folds)[0]
    base = prepare("svm_rbf_dtw", toy.matrices, split)
    wide = prepare("svm_rbf_dtw", toy.matrices, split, sigma_scale=2.0)
    assert base.record["sigma_scale"] == 1.0 and wide.record["sigma_scale"] == 2.0
    assert wide.record["sigma_median"] == base.record["sigma"]
    assert wide.record["sigma"] == [pytest.approx(2.0 * base.record["sigma"][0])]
    block = toy.matrices[0][np.ix_(split.train, split.train)]
    np.testing.assert_allclose(wide.Xtr, np.exp(-(block / (2.0 * base.record["sigma"][0])) ** 2))


def test_sigma_and_c_are_chosen_jointly_by_the_inner_cv(toy):
    split = fold_splits(toy.folds)[0]
    grid = [0.01, 0.1, 1.0, 10.0]
    C, s, rec = select_params("svm_rbf_dtw", toy, split.train, grid, SIGMAS)
    table = rec["scores_by_sigma"]
    assert sorted(table) == SIGMAS and all(sorted(v) == grid for v in table.values())
    best = max(v for per_c in table.values() for v in per_c.values())
    assert table[s][C] == best and rec["sigma_scale"] == s
    assert rec["scores"] == table[s]  # the C curve at the chosen width
    assert s != 1.0  # on this fold a wider kernel wins: the grid matters
    # every inner split is prepared once per s, on its own training sequences
    assert len(rec["inner"]) == len(SIGMAS) * len(set(toy.folds[split.train].tolist()))
    for entry in rec["inner"]:
        r = entry["record"]
        assert r["sigma_scale"] == entry["sigma_scale"]
        assert set(r["sigma_fitted_on"].tolist()) == set(entry["train"].tolist())
    # classifiers without a width ignore the grid
    C_lin, s_lin, rec_lin = select_params("svm_linear", toy, split.train, grid, SIGMAS)
    assert s_lin is None and "scores_by_sigma" not in rec_lin
    C_ref, _, rec_ref = select_params("svm_linear", toy, split.train, grid)
    assert (C_lin, rec_lin["scores"]) == (C_ref, rec_ref["scores"])


def test_sigma_ties_go_to_one_then_nearest_one_then_larger_then_smallest_c(
        make_clustered, make_problem_from):
    tie = 0.8
    for keys, expected in (
        ([(0.5, 0.1), (1.0, 10.0), (2.0, 0.01)], (1.0, 10.0)),  # s = 1 first, before C
        ([(0.5, 0.1), (2.0, 1.0)], (2.0, 1.0)),  # equally near 1 by ratio: the larger s
        ([(0.25, 0.01), (0.5, 10.0), (4.0, 0.1)], (0.5, 10.0)),  # nearest 1 by ratio
        ([(1.0, 10.0), (1.0, 0.1)], (1.0, 0.1)),  # then the smallest C
        ([(None, 10.0), (None, 1.0)], (None, 1.0)),  # no width: the smallest C
    ):
        scores = {k: tie for k in keys}
        scores[(3.0, 100.0)] = tie - 0.1  # a lower score never wins
        assert best_of(scores) == expected, keys
    assert best_of({(1.0, 0.1): 0.5, (2.0, 1.0): 0.6}) == (2.0, 1.0)  # the score comes first
    # end to end: separable clusters score 1 everywhere -> s = 1 and the smallest C
    index, D = make_clustered(n_groups=10, spread=30.0, seed=2)
    p = make_problem_from(index, D)
    C, s, rec = select_params("svm_rbf_dtw", p, fold_splits(p.folds)[0].train, [0.1, 1.0, 10.0],
                              SIGMAS)
    assert all(v == 1.0 for per_c in rec["scores_by_sigma"].values() for v in per_c.values())
    assert (s, C) == (1.0, 0.1)


def test_c_grid_reuse_never_crosses_kernels(toy):
    """The inner scores of every (s, C) equal those of fresh, unchained fits."""
    split = fold_splits(toy.folds)[1]
    grid = [0.01, 0.1, 1.0, 10.0, 100.0]
    _, _, rec = select_params("svm_rbf_dtw", toy, split.train, grid, SIGMAS)
    codes = toy.label_codes()
    for s in SIGMAS:
        for c in grid:
            accs = []
            for entry in (e for e in rec["inner"] if e["sigma_scale"] == s):
                sp = Split(entry["fold"], entry["train"], entry["test"])
                prep = prepare("svm_rbf_dtw", toy.matrices, sp, sigma_scale=s)
                _, pred = decide(prep, codes, len(toy.classes), c)  # no previous model
                accs.append(np.mean(pred == codes[sp.test]))
            assert rec["scores_by_sigma"][s][c] == pytest.approx(np.mean(accs), abs=1e-12)


def test_fixed_c_with_a_sigma_grid_chooses_s_alone(toy):
    split = fold_splits(toy.folds)[0]
    fr = run_fold("svm_rbf_dtw", toy, split, C=10.0, C_select="fixed", sigma_grid=SIGMAS)
    assert fr.C == 10.0
    scores = fr.record["inner_cv"]["scores_by_sigma"]
    assert all(list(v) == [10.0] for v in scores.values())
    best = max(v[10.0] for v in scores.values())
    assert scores[fr.record["sigma_scale"]][10.0] == best
    # a one-value grid runs no inner CV at a fixed C (the former behaviour)
    plain = run_fold("svm_rbf_dtw", toy, split, C=10.0, C_select="fixed", sigma_grid=[1])
    assert "inner_cv" not in plain.record and plain.record["sigma_scale"] == 1.0


def test_default_sigma_grid_is_the_former_behaviour(toy):
    grid = [0.01, 1.0, 10.0]
    old = cross_validate(toy, "svm_rbf_dtw", C_grid=grid, C_select="inner_cv")
    new = cross_validate(toy, "svm_rbf_dtw", C_grid=grid, C_select="inner_cv", sigma_grid=[1.0])
    assert old.parameters["sigma_grid"] == new.parameters["sigma_grid"] == [1.0]
    for a, b in zip(old.folds, new.folds, strict=True):
        assert a.C == b.C and a.record["sigma"] == b.record["sigma"]
        np.testing.assert_array_equal(a.decision, b.decision)


def test_bad_sigma_grid_is_a_config_error(toy):
    split = fold_splits(toy.folds)[0]
    for bad in ([], [0.0, 1.0], [-1.0], [float("nan")]):
        with pytest.raises(ConfigError, match="sigma grid"):
            run_fold("svm_rbf_dtw", toy, split, sigma_grid=bad)
    assert check_sigma_grid([2, 1, 2]) == [1.0, 2.0]


def test_kept_gram_matrices_give_the_bits_of_the_linear_kernel(toy):
    """svm_linear on the kept Gram matrices (an inner CV's grid, ``keep_kernels``) decides
    bit for bit as on the standardised rows, C after C along the grid (each fit reusing the
    previous C's SVMs), and computes each Gram matrix once."""
    split = fold_splits(toy.folds)[1]
    codes = toy.label_codes()
    kept = prepare("svm_linear", toy.matrices, split)
    kept.keep_kernels = True
    plain = prepare("svm_linear", toy.matrices, split)
    for c in (0.01, 1.0, 100.0):
        dec_k, pred_k = decide(kept, codes, len(toy.classes), c)
        dec_p, pred_p = decide(plain, codes, len(toy.classes), c)
        assert np.array_equal(dec_k, dec_p) and np.array_equal(pred_k, pred_p)
        gram = kept.train_gram()
        assert kept.train_gram() is gram and kept.test_gram() is kept.test_gram()
    assert plain._train_gram is None and plain._test_gram is None
