"""Figure-3 similarity: block ratio by hand, median scaling, class order, pose choice."""

from __future__ import annotations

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
