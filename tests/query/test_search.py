"""Exact top-k DTW search: equal to brute force on random and real SBU features."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from srbp.dtw import cross_distances
from srbp.dtw.store import load_feature_sequences
from srbp.errors import DTWInputError
from srbp.query.search import Library, topk
from tests.query.reference_dtw import all_distances, brute_force

SWAP = np.r_[6:12, 0:6]


def random_library(n: int = 400, d: int = 12, seed: int = 0):
    rng = np.random.default_rng(seed)
    protos = [np.cumsum(rng.normal(size=(30, d)), axis=0) * 0.2 for _ in range(5)]
    seqs = []
    for i in range(n):
        T = int(rng.integers(3, 40))
        base = protos[i % 5]
        t = np.sort(rng.uniform(0, 29, T))
        x = np.stack([np.interp(t, np.arange(30), base[:, k]) for k in range(d)], axis=1)
        seqs.append(x + rng.normal(0, 0.3, x.shape))
    return seqs


@pytest.mark.parametrize("window", [None, 1, 4])
@pytest.mark.parametrize("perms", [None, [np.arange(12), SWAP]])
@pytest.mark.parametrize("k", [1, 7, 400])
def test_topk_equals_brute_force_on_random_data(window, perms, k):
    seqs = random_library()
    lib = Library.from_sequences(seqs, dtype=np.float64)
    rng = np.random.default_rng(1)
    for q in (seqs[3][::-1] + rng.normal(0, 0.1, seqs[3].shape), rng.normal(size=(17, 12)),
              seqs[10][:1]):
        got = topk(lib, q, k, window, perms)
        ref = brute_force(lib, q, k, window, perms)
        assert np.array_equal(got.index, ref.index)
        assert np.array_equal(got.distance, ref.distance)  # the same sums, bit for bit
        assert np.array_equal(got.perm, ref.perm)


@pytest.mark.parametrize("perms", [None, [np.arange(12), SWAP]])
@pytest.mark.parametrize("k", [1, 7])
def test_a_bound_changes_nothing_but_the_work(perms, k):
    """``bound`` (an upper bound on the k-th distance known beforehand, as ``srbp query``
    passes from the matrix code) abandons the DTWs above it from the start and gives the
    unbounded result bit for bit; a bound below the k-th distance falls back to the unbounded
    search."""
    seqs = random_library()
    lib = Library.from_sequences(seqs, dtype=np.float64)
    q = seqs[3][::-1] + np.random.default_rng(1).normal(0, 0.1, seqs[3].shape)
    ref = topk(lib, q, k, 4, perms)
    kth = float(ref.distance[-1])
    for bound in (kth * (1 + 1e-6), kth * 1.5, kth * 0.5, 0.0):
        got = topk(lib, q, k, 4, perms, bound=bound)
        assert np.array_equal(got.index, ref.index)
        assert np.array_equal(got.distance, ref.distance)
        assert np.array_equal(got.perm, ref.perm)
    tight = topk(lib, q, k, 4, perms, bound=kth * (1 + 1e-6))
    assert tight.stats["dtw_completed"] <= ref.stats["dtw_completed"]
    assert tight.stats["dtw_abandoned"] >= ref.stats["dtw_abandoned"]
    with pytest.raises(DTWInputError, match="bound"):
        topk(lib, q, k, 4, perms, bound=-1.0)


def test_prepared_references_give_cross_distances_bit_for_bit():
    """:func:`srbp.dtw.matrix.prepare_references` (what ``srbp query`` prepares once per
    library) gives :func:`cross_distances`'s distances and winners exactly."""
    from srbp.dtw.matrix import prepare_references

    seqs = random_library(n=80)
    qs = [seqs[5] + 0.25, seqs[40][::2]]
    center = np.concatenate(seqs).mean(axis=0)
    for perms in (None, np.stack([np.arange(12), SWAP])):
        refs = prepare_references(seqs, center, perms)
        kw = {} if perms is None else {"return_permutation": True}
        got = cross_distances(qs, refs, 3, **kw)
        want = cross_distances(qs, seqs, 3, center=center, perms=perms, **kw)
        for g, w in zip(got if perms is not None else [got], want if perms is not None
                        else [want], strict=True):
            assert np.array_equal(g, w)
    with pytest.raises(DTWInputError, match="prepared"):
        cross_distances(qs, refs, 3, center=center)


@pytest.mark.parametrize("window", [None, 3])
def test_brute_force_is_srbp_dtw(window):
    """The search's DTW is srbp.dtw's (cross_distances), minimised over the permutations."""
    seqs = random_library(n=60)
    q = seqs[0] + 0.5
    lib = Library.from_sequences(seqs, dtype=np.float64)
    d, which = all_distances(lib, q, window, [np.arange(12), SWAP])
    ref = cross_distances([q, q[:, SWAP]], seqs, window=window)
    np.testing.assert_allclose(d, ref.min(axis=0), rtol=1e-9)
    assert np.array_equal(which, np.argmin(ref, axis=0))


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_float32_library_is_exact_to_1e6_relative():
    seqs = random_library()
    q = seqs[5] + 0.05
    f64 = topk(Library.from_sequences(seqs, dtype=np.float64), q, 10)
    f32 = topk(Library.from_sequences(seqs, dtype=np.float32), q, 10)
    assert np.array_equal(f64.index, f32.index)
    np.testing.assert_allclose(f32.distance, f64.distance, rtol=1e-6)


def test_ties_go_to_the_smaller_index():
    seqs = random_library(n=50)
    seqs = [*seqs, seqs[7].copy(), seqs[7].copy()]
    lib = Library.from_sequences(seqs, dtype=np.float64)
    got = topk(lib, seqs[7], 3)
    assert list(got.index) == [7, 50, 51] and got.distance[0] == 0.0


def test_bounds_prune_and_stats_add_up():
    seqs = random_library(n=2000)
    got = topk(Library.from_sequences(seqs), seqs[11] + 0.01, 10, window=4)
    s = got.stats
    assert s["pairs"] == 2000 and s["dtw_started"] < 2000 * 0.8
    assert s["dtw_started"] == s["dtw_abandoned"] + s["dtw_completed"]


def test_bad_query_is_refused():
    lib = Library.from_sequences(random_library(n=5))
    with pytest.raises(DTWInputError, match="dimension"):
        topk(lib, np.zeros((4, 3)))
    with pytest.raises(DTWInputError, match="NaN"):
        topk(lib, np.full((4, 12), np.nan))
    with pytest.raises(DTWInputError, match="permute"):
        topk(lib, np.zeros((4, 12)), perms=[np.zeros(12, dtype=int)])


def test_topk_equals_brute_force_on_real_sbu_features(library: Path):
    files = sorted((library / "features" / "sbu" / "jd").glob("*.parquet"))
    ids, seqs, _ = load_feature_sequences(files)
    lib = Library.from_sequences(seqs, ids, dtype=np.float32)
    rng = np.random.default_rng(3)
    for i in (0, 17, 40):
        q = seqs[i] + rng.normal(0, 0.01, seqs[i].shape)
        got = topk(lib, q, 10)
        ref = brute_force(lib, q, 10)
        assert np.array_equal(got.index, ref.index)
        assert np.array_equal(got.distance, ref.distance)
        exact = cross_distances([q], seqs)[0]
        np.testing.assert_allclose(got.distance, np.sort(exact)[:10], rtol=1e-6)
