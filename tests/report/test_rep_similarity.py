"""Figure-3 similarity: block ratio by hand, median scaling, class order, pose choice."""

from __future__ import annotations

import itertools

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from srbp.report.similarity import (
    class_order,
    euclidean_distances,
    order_by_class,
    representative_poses,
    similarity_from_distances,
    within_between_ratio,
)


def test_within_between_ratio_on_block_matrix():
    S = np.array([[1.0, 0.8, 0.2, 0.2],
                  [0.8, 1.0, 0.2, 0.2],
                  [0.2, 0.2, 1.0, 0.6],
                  [0.2, 0.2, 0.6, 1.0]])
    r = within_between_ratio(S, ["a", "a", "b", "b"])
    assert r.mean_within == pytest.approx(0.7)  # (0.8 + 0.8 + 0.6 + 0.6) / 4, no diagonal
    assert r.mean_between == pytest.approx(0.2)
    assert r.ratio == pytest.approx(3.5)
    assert within_between_ratio(np.ones((3, 3)), ["a", "a", "b"]).ratio == 1.0
    assert np.isnan(within_between_ratio(np.ones((2, 2)), ["a", "b"]).ratio)  # no within pair


def test_similarity_uses_median_offdiagonal_distance():
    D = np.array([[0.0, 1.0, 2.0], [1.0, 0.0, 3.0], [2.0, 3.0, 0.0]])  # median 2
    S = similarity_from_distances(D)
    np.testing.assert_allclose(S, np.exp(-(D / 2.0) ** 2))
    np.testing.assert_allclose(np.diag(S), 1.0)
    assert S[0, 2] == pytest.approx(np.exp(-1.0))


def test_euclidean_distances():
    X = np.array([[0.0, 0.0], [3.0, 4.0], [0.0, 1.0]])
    np.testing.assert_allclose(euclidean_distances(X),
                               [[0, 5, 1], [5, 0, np.sqrt(18)], [1, np.sqrt(18), 0]])


def test_class_order_sbu_then_sorted():
    assert class_order(["punching", "approaching", "hugging"]) == [
        "approaching", "hugging", "punching"]
    assert class_order(["kicking", "departing"]) == ["departing", "kicking"]
    assert class_order(["z", "b"]) == ["b", "z"]
    order = order_by_class(["s3", "s1", "s2", "s0"], ["pushing", "kicking", "pushing", "kicking"])
    assert order.tolist() == [3, 1, 2, 0]  # kicking before pushing (SBU order), then by id


def test_representative_poses(tmp_path):
    # seq a: frames 0..4, middle = frame 2; column sums largest at frame 4 (not finite: frame 3)
    # seq b: frames 0..1, middle = frame 0; all-NaN seq c is left out
    sid = ["a"] * 5 + ["b"] * 2 + ["c"]
    frame = [0, 1, 2, 3, 4, 0, 1, 0]
    f1 = [0.0, 1.0, 2.0, np.nan, 9.0, 5.0, 6.0, np.nan]
    f2 = [0.0, 0.0, 0.0, 100.0, 0.0, 1.0, -7.0, np.nan]
    path = tmp_path / "feat.parquet"
    pq.write_table(pa.table({"sequence_id": sid, "frame": pa.array(frame, pa.int32()),
                             "inter.x": f1, "intra.y": f2}), path)
    ids, X, cols = representative_poses(path, "middle")
    assert ids == ["a", "b"] and cols == ["inter.x", "intra.y"]
    # seq a: finite frames 0,1,2,4 -> position (4-1)//2 = 1 -> frame 1
    np.testing.assert_allclose(X, [[1.0, 0.0], [5.0, 1.0]])
    ids, X, _ = representative_poses(path, "max_total")
    np.testing.assert_allclose(X, [[9.0, 0.0], [5.0, 1.0]])
    ids, X, cols = representative_poses(path, "max_total", column_pattern="^intra")
    assert cols == ["intra.y"]
    # finiteness is judged on the selected columns only: frame 3 of a now counts
    np.testing.assert_allclose(X, [[100.0], [1.0]])
    with pytest.raises(ValueError):
        representative_poses(path, "random")


def test_max_total_ties_go_to_earliest_frame(tmp_path):
    path = tmp_path / "tie.parquet"
    pq.write_table(pa.table({"sequence_id": ["a"] * 3, "frame": pa.array([0, 1, 2], pa.int32()),
                             "u": [1.0, 2.0, 0.0], "v": [1.0, 0.0, 2.0]}), path)
    _, X, _ = representative_poses(path, "max_total")
    np.testing.assert_allclose(X, [[1.0, 1.0]])


def test_unordered_pose_distances_take_the_closer_people_order():
    from srbp.report.similarity import euclidean_distances, unordered_pose_distances

    cols = ["A.p~B.q", "A.q~B.p", "A.p~A.q", "B.p~B.q", "A.p~B.p"]
    swap = [1, 0, 3, 2, 4]
    rng = np.random.default_rng(0)
    X = rng.normal(size=(6, 5))
    X[3] = X[1][swap]  # pose 3 is pose 1 with the people exchanged
    D = unordered_pose_distances(X, cols)
    brute = np.minimum(euclidean_distances(X), np.sqrt(((X[:, None] - X[None][:, :, swap])
                                                        ** 2).sum(-1)))
    np.fill_diagonal(brute, 0)
    np.testing.assert_allclose(D, brute, atol=1e-12)
    assert D[1, 3] == pytest.approx(0, abs=1e-7) and euclidean_distances(X)[1, 3] > 0.5


def test_row_rank_shows_every_row_on_its_own_scale():
    from srbp.report.similarity import row_rank

    S = np.array([[1.0, 0.9, 0.8, 0.1],
                  [0.9, 1.0, 1e-9, 2e-9],   # a row of tiny similarities still spans 0..1
                  [0.8, 1e-9, 1.0, 0.5],
                  [0.1, 2e-9, 0.5, 1.0]])
    R = row_rank(S)
    assert np.all(np.diag(R) == 1.0)
    np.testing.assert_allclose(R[0], [1.0, 1.0, 0.5, 0.0])
    np.testing.assert_allclose(R[1], [1.0, 1.0, 0.0, 0.5])
    assert R.min() == 0.0 and R.max() == 1.0


# The row-block computation against the whole-matrix formulas it replaced (bit for bit).

def _naive_ratio(S, labels):
    lab = np.asarray(labels, dtype=object)
    same = lab[:, None] == lab[None, :]
    off = ~np.eye(len(lab), dtype=bool)
    w, b = S[same & off], S[~same]
    mw = float(w.mean()) if w.size else float("nan")
    mb = float(b.mean()) if b.size else float("nan")
    return mw, mb, (mw / mb if b.size and mb > 0 else float("nan"))


def _naive_rank(S):
    from scipy.stats import rankdata

    n = S.shape[0]
    R = np.ones((n, n))
    off = ~np.eye(n, dtype=bool)
    R[off] = ((rankdata(S[off].reshape(n, n - 1), axis=1) - 1.0) / (n - 2)).ravel()
    return R


def _distances(n, seed=3):
    rng = np.random.default_rng(seed)
    D = rng.random((n, n)) * 5.0
    D += D.T
    np.fill_diagonal(D, 0.0)
    return D


@pytest.mark.parametrize("n", [0, 1, 7, 128, 129, 1000, 70_001, 300_017])
@pytest.mark.parametrize("leaf", [128, 1000, 1 << 16])
def test_pairwise_sum_is_numpys_sum_bit_for_bit(n, leaf):
    from srbp.report.similarity import PairwiseSum

    rng = np.random.default_rng(n)
    x = rng.random(n) * rng.choice([1e-6, 1.0, 1e6], size=n)
    acc = PairwiseSum(n, leaf)
    cuts = np.sort(rng.integers(0, n + 1, 5)) if n else []
    for part in np.split(x, cuts):
        acc.add(part)
    assert acc.total() == np.add.reduce(x)
    assert (acc.total() / n == x.mean()) if n else acc.total() == 0.0


def test_pairwise_sum_checks_the_count():
    from srbp.report.similarity import PairwiseSum

    acc = PairwiseSum(3)
    acc.add(np.ones(2))
    with pytest.raises(ValueError, match="fewer"):
        acc.total()
    with pytest.raises(ValueError, match="more than"):
        acc.add(np.ones(2))


@pytest.mark.parametrize("n", [3, 40, 301])
def test_within_between_ratio_equals_the_masked_means(n):
    rng = np.random.default_rng(n)
    S = np.exp(-_distances(n) ** 2)
    labels = [f"c{k}" for k in rng.integers(0, 5, n)]  # not in class order
    r = within_between_ratio(S, labels)
    assert (r.mean_within, r.mean_between, r.ratio) == _naive_ratio(S, labels)


def test_median_offdiagonal_is_the_median_of_the_upper_triangle():
    from srbp.report.similarity import median_offdiagonal, median_scale

    D = _distances(101)
    iu = np.triu_indices(101, k=1)
    assert median_scale(D) == float(np.median(D[iu]))
    p = np.random.default_rng(0).permutation(101)[:60]
    sub = D[np.ix_(p, p)]
    assert median_offdiagonal(D, p) == float(np.median(sub[np.triu_indices(60, k=1)]))
    assert median_offdiagonal(D, p[:1]) == 1.0 and median_scale(np.zeros((3, 3))) == 1.0


@pytest.mark.parametrize("n", [3, 97, 250])
def test_similarity_image_equals_the_whole_matrix_steps(n):
    """Ratios and ranks from row blocks of D, through positions (a subset, reordered), are
    those of the old steps on the class-ordered submatrix, bit for bit."""
    from srbp.report.similarity import median_offdiagonal, row_rank, similarity_image

    rng = np.random.default_rng(n)
    D = _distances(n + 5)
    keep = np.sort(rng.permutation(n + 5)[:n])
    labels = np.array([f"c{k}" for k in rng.integers(0, 4, n)], dtype=object)
    ids = [f"s{i}" for i in range(n)]
    order = order_by_class(ids, labels)
    rows = keep[order]
    sub = D[np.ix_(rows, rows)]
    S = np.exp(-(sub / float(np.median(sub[np.triu_indices(n, k=1)]))) ** 2)
    assert median_offdiagonal(D, rows) == float(np.median(sub[np.triu_indices(n, k=1)]))
    got = similarity_image(D, labels[order], rows, median_offdiagonal(D, rows))
    assert got.edges is None
    assert (got.ratio.mean_within, got.ratio.mean_between,
            got.ratio.ratio) == _naive_ratio(S, labels[order])
    assert np.array_equal(got.image, _naive_rank(S))
    assert np.array_equal(row_rank(S), _naive_rank(S))
    assert np.array_equal(similarity_from_distances(sub), S)


def test_large_images_are_cell_means_within_classes():
    from srbp.report.similarity import (
        IMAGE_ITEMS_MAX,
        image_edges,
        median_offdiagonal,
        similarity_image,
    )

    n = 1234
    rng = np.random.default_rng(1)
    labels = np.array(sorted(f"c{k}" for k in rng.integers(0, 6, n)), dtype=object)
    assert image_edges(labels[:IMAGE_ITEMS_MAX]) is None
    edges = image_edges(labels)
    sizes = np.diff(edges)
    assert edges[0] == 0 and edges[-1] == n and sizes.min() >= 1
    assert len(sizes) <= IMAGE_ITEMS_MAX + 6
    assert sizes.max() <= -(-n // IMAGE_ITEMS_MAX)
    for a, b in itertools.pairwise(edges):  # a cell holds one class
        assert len(set(labels[a:b])) == 1
    D = _distances(n)
    p = np.arange(n)
    got = similarity_image(D, labels, p, median_offdiagonal(D, p), edges)
    full = similarity_image(D, labels, p, median_offdiagonal(D, p))
    assert got.ratio == full.ratio
    k, m = 5, len(sizes) - 1
    block = full.image[edges[k]:edges[k + 1], edges[m]:edges[m + 1]]
    assert got.image[k, m] == pytest.approx(block.mean(), rel=1e-12)
    assert got.image.shape == (len(sizes), len(sizes))


def test_pose_distances_in_place_equal_the_whole_matrix_formulas():
    from srbp.report.similarity import unordered_pose_distances

    cols = ["A.p~B.q", "A.q~B.p", "A.p~A.q", "B.p~B.q", "A.p~B.p"]
    rng = np.random.default_rng(5)
    X = rng.normal(size=(300, 5))
    X[7] = X[3]  # a zero distance off the diagonal
    sq = np.sum(X * X, axis=1)
    d2 = sq[:, None] + sq[None, :] - 2.0 * (X @ X.T)
    np.maximum(d2, 0.0, out=d2)
    np.fill_diagonal(d2, 0.0)
    assert np.array_equal(euclidean_distances(X), np.sqrt(d2))
    best = None
    from srbp.dtw.people import representation_permutations

    for p in representation_permutations([cols])[0]:
        d2 = sq[:, None] + sq[None, :] - 2.0 * (X @ X[:, p].T)
        best = d2 if best is None else np.minimum(best, d2)
    np.maximum(best, 0.0, out=best)
    np.fill_diagonal(best, 0.0)
    assert np.array_equal(unordered_pose_distances(X, cols), np.sqrt(np.minimum(best, best.T)))


def test_pose_distances_by_gram_panels(monkeypatch):
    """Above GRAM_ROWS poses the Gram matrix is computed panel by panel: each panel's entries
    are those of the whole product (to the last bits BLAS may round differently), and at most
    GRAM_ROWS poses the panel is the whole matrix (the exact formula above)."""
    from srbp.report import similarity
    from srbp.report.similarity import unordered_pose_distances

    cols = ["A.p~B.q", "A.q~B.p", "A.p~A.q", "B.p~B.q", "A.p~B.p"]
    X = np.random.default_rng(6).normal(size=(203, 5))
    whole = unordered_pose_distances(X, cols)
    monkeypatch.setattr(similarity, "GRAM_ROWS", 37)  # 6 panels, the last one short
    panels = unordered_pose_distances(X, cols)
    np.testing.assert_allclose(panels, whole, rtol=1e-12, atol=1e-12)
    assert np.array_equal(panels, panels.T) and np.all(np.diag(panels) == 0.0)
