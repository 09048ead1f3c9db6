"""``srbp query``'s distances are the matrix code's: a library sequence queried gets its row of
the library's matrix; its neighbours are the exact top k of the brute-force reference."""

from __future__ import annotations

import numpy as np
import pytest

from srbp.dtw.people import inverse_indices
from srbp.dtw.store import read_matrix, read_permutations
from srbp.query.engine import Engine
from tests.query.reference_dtw import brute_force

#: library sequences queried (the mini library's first, one inside, its last)
SEQS = ("sbu/s01s02/01/001", "sbu/s01s03/06/001", "sbu/s02s01/08/001")


@pytest.mark.parametrize(("model", "matrix"), [("jd", "jd"), ("jd.unordered", "jd.unordered")])
def test_a_library_sequence_gets_its_matrix_row(library, sbu_root, model, matrix):
    """Every distance of the answer (the library is the training set: every sequence) is the
    stored matrix's entry, bit for bit except where BLAS rounds the pair's dot products in a
    product of another shape (the matrix's blocks hold other sequences beside the query's): at
    most 2 ulp there, and those are few."""
    eng = Engine(library, "sbu", model, k=5)
    ids, D = read_matrix(library / "dtw" / "sbu" / matrix)
    assert ids == eng.reps[0].ids
    exact = total = 0
    for seq in SEQS:
        if seq not in ids:
            pytest.skip(f"{seq} is not in the mini library")
        a = eng.answer(sbu_root / seq.removeprefix("sbu/"))
        row = D[ids.index(seq)]
        d = a.distances[0]
        assert not np.isnan(d).any()
        np.testing.assert_array_max_ulp(d, row, maxulp=2)
        exact += int((d == row).sum())
        total += len(row)
        assert a.neighbours[0]["sequence_id"] == seq and a.neighbours[0]["distance"] == 0.0
        for n in a.neighbours:  # the listed distances are the answer's
            assert n["distance"] == d[ids.index(n["sequence_id"])]
    assert exact >= 0.9 * total


def test_unordered_orderings_are_the_matrix_winners(library, sbu_root):
    """People unordered: the person ordering of each distance to a training sequence is the
    stored matrix's winning permutation (which permutes the library sequence: the query
    permuted by its inverse)."""
    eng = Engine(library, "sbu", "jd.unordered", k=5)
    ids, W, _roles = read_permutations(library / "dtw" / "sbu" / "jd.unordered")
    inv = inverse_indices(eng.reps[0].perms)
    seq = SEQS[1]
    a = eng.answer(sbu_root / seq.removeprefix("sbu/"))
    neighbours = [ids.index(n["sequence_id"]) for n in a.neighbours]
    keep = np.setdiff1d(np.arange(len(ids)), neighbours)  # (theirs: the search's, tested below)
    assert np.array_equal(a.orderings[0][keep], inv[W[ids.index(seq)].astype(np.int64)][keep])


def test_neighbours_are_the_brute_force_top_k(library, sbu_root):
    """The neighbours (the library is the training set: its k smallest matrix-code distances)
    are the brute-force reference's top k (local costs from the frames' differences), in its
    order, with its person orderings."""
    eng = Engine(library, "sbu", "jd.unordered", k=7)
    rep = eng.reps[0]
    for cap in ("s03s04/01/001", "s01s02/04/001"):
        a = eng.answer(sbu_root / cap)
        ref = brute_force(rep.library, a.query_seqs[0], 7, rep.rep.window, list(rep.perms))
        assert [n["sequence_id"] for n in a.neighbours] == [rep.ids[i] for i in ref.index]
        assert [n["person_order"] for n in a.neighbours] == [
            eng.ordering_label(rep, int(p)) for p in ref.perm]
        np.testing.assert_allclose([n["distance"] for n in a.neighbours], ref.distance,
                                   rtol=1e-9, atol=1e-12)


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_a_library_beyond_the_training_set_is_searched(library, sbu_root):
    """When the library holds sequences the model was not trained on (so without a
    matrix-code distance), the neighbours come from :func:`srbp.query.search.topk`, bounded by
    the training distances: still the brute-force top k, the nearest non-training sequences
    included."""
    eng = Engine(library, "sbu", "jd.unordered", k=6)
    rep = eng.reps[0]
    a = eng.answer(sbu_root / "s01s03/06/001")
    first = [rep.ids.index(n["sequence_id"]) for n in a.neighbours[:3]]
    eng.train_lib = np.setdiff1d(eng.train_lib, first)  # as if never trained on
    dist = a.distances[0].copy()
    dist[first] = np.nan
    near, perm = eng._nearest(a.query_seqs[0], dist, a.orderings[0].copy())
    ref = brute_force(rep.library, a.query_seqs[0], 6, rep.rep.window, list(rep.perms))
    assert np.array_equal(near, ref.index) and np.array_equal(perm, ref.perm)
    assert list(near[:3]) == first
    # the neighbours outside the training set get the matrix code's distances and orderings
    which = a.orderings[0].copy()
    which[first] = -1
    eng._add_neighbours(rep, a.query_seqs[0], near, dist, which)
    np.testing.assert_allclose(dist[first], a.distances[0][first], rtol=1e-12, atol=1e-12)
    assert np.array_equal(which[first], a.orderings[0][first])
